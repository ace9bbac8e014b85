"""Which processes of a set are on the control path (process_set.is_control): they get the realtime control priority.
On a terrain the vehicle is one (the legs touch down by its GROUND_CONTACT, docs/terrain.md)."""

from asvctl import process_set


def test_the_supervisor_and_the_legs_always_the_observers_never():
    for name in ("supervisor", "leg1", "leg6"):
        assert process_set.is_control(name)
    for name in ("recorder", "terrain", "display", "vehicle", None):
        assert not process_set.is_control(name)


def test_the_vehicle_is_a_control_process_with_a_terrain_or_the_leg_bus():
    assert process_set.is_control("vehicle", terrain=True)
    assert process_set.is_control("vehicle", leg_bus=True)
    assert not process_set.is_control("terrain", terrain=True)  # the terrain model stays an observer
    assert not process_set.is_control("arbiter0", terrain=True)
    assert process_set.is_control("arbiter0", leg_bus=True)

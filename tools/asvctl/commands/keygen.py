"""./asv keygen FILE: a new command key for ./asv up --command-key (docs/security.md "Authenticated commands")."""

from ..errors import UsageError

NAME = "keygen"
ORDER = 58
HELP = "write a new command key (32 random bytes as hex, mode 0600) for ./asv up/drive/fault --command-key"
DESCRIPTION = """\
Write a new command key to FILE: 32 random bytes from the operating system (Python's secrets), as 64 hex
digits and a newline, mode 0600. An existing FILE is never replaced. Give the same file to ./asv up
--command-key, ./asv drive --command-key and ./asv fault --command-key; copy it to every board of a set by a
channel you trust (docs/security.md "Authenticated commands")."""


def add_arguments(p):
    p.add_argument("file", metavar="FILE", help="the key file to create")


def run(args):
    from ..lcm_tools import command_auth

    try:
        command_auth.write_key(args.file)
    except FileExistsError:
        raise UsageError(f"{args.file} exists: a key file is never replaced (remove it first)") from None
    except OSError as e:
        raise UsageError(f"{args.file}: {e.strerror}") from None
    key = command_auth.load_key(args.file)
    print(f"{args.file}: new command key, key id {command_auth.key_id(key).hex()} (mode 0600)", flush=True)
    return 0

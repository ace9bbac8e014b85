#include "asv/trace_writer.hpp"

#include <cerrno>
#include <cmath>
#include <cstring>
#include <stdexcept>

#include "asv/constants.hpp"
#include "asv/dyn_group.hpp"
#include "asv/number_text.hpp"

namespace asv {

std::string trace_header(bool bus, bool law) {
  std::string h = "t,gait,x,y,z,roll,pitch,yaw,vx,vy,vz,wx,wy,wz,period,warn_cwv,warn_decel";
  for (int i = 1; i <= 6; ++i) {
    const std::string p = ",leg" + std::to_string(i) + "_";
    h += p + "state" + p + "ex" + p + "ey" + p + "ez" + p + "bx" + p + "by" + p + "bz" + p + "d1" + p + "d2" + p +
         "theta";
  }
  h += ",tick,mode,margin,warnings";
  if (bus)  // the leg bus's group (docs/trace_format.md "The bus group")
    for (int i = 1; i <= 6; ++i) {
      const std::string p = ",leg" + std::to_string(i) + "_bus_";
      for (const char* c : {"d1", "d2", "theta", "err_d1", "err_d2", "err_theta", "valid", "status", "fault",
                            "bad_ticks", "e2e_accepted", "e2e_lost", "e2e_repeated", "e2e_wrong_sequence",
                            "e2e_bad_crc", "e2e_format", "clamped", "missing"})
        h += p + c;
    }
  if (law)  // the laws' group (docs/trace_format.md "The law group")
    for (const char* c : {"period_law", "steering_law", "max_excursion", "objective", "worst_leg", "yaw_offset",
                          "predicted_margin", "target_period"})
      h += std::string(",law_") + c;
  return h + '\n';
}

void append_law_columns(std::string& r, const law_state_t& l) {
  auto num = [&](double v) {
    r += ',';
    append_number(r, v);
  };
  r += l.period_law == law_state_t::PERIOD_STABILITY ? ",stability" : ",listing";
  r += l.steering_law == law_state_t::STEERING_MINMAX ? ",minmax" : ",centroid";
  num(l.max_excursion);
  num(l.objective);
  r += ',' + std::to_string(l.worst_leg);
  num(l.yaw_offset);
  num(l.predicted_margin);
  num(l.target_period);
}

void append_bus_columns(std::string& r, const std::array<leg_actuators_t, 6>& actuators) {
  auto num = [&](double v) {
    r += ',';
    append_number(r, v);
  };
  auto integer = [&](int64_t v) {
    r += ',';
    r += std::to_string(v);
  };
  for (const leg_actuators_t& a : actuators) {
    for (double v : a.measured) num(v);
    for (double v : a.tracking_error) num(v);
    integer(a.feedback_valid ? 1 : 0);
    integer(a.status);
    integer(a.actuator_fault ? 1 : 0);
    integer(a.bad_ticks);
    integer(a.e2e_accepted);
    integer(a.e2e_lost);
    integer(a.e2e_repeated);
    integer(a.e2e_wrong_sequence);
    integer(a.e2e_bad_crc);
    integer(a.e2e_format);
    integer(a.clamped);
    integer(a.missing_feedback);
  }
}

std::string trace_row(const body_state_t& b, const std::array<leg_state_t, 6>& legs) {
  std::string r;
  r.reserve(1400);
  auto num = [&](double v) {
    r += ',';
    append_number(r, v);
  };
  append_number(r, b.t);
  r += b.gait == body_state_t::GAIT_CREEP ? ",creep" : b.gait == 2 ? ",ftl" : ",wave";
  for (double v : b.position) num(v);
  for (double v : b.euler) num(v);
  for (double v : b.rates) num(v);
  // standing: the listing's LONG_TIME-scale periods are written as inf
  num(std::abs(b.period) >= thesis::kStandingPeriod ? std::copysign(INFINITY, b.period) : b.period);
  r += (b.warnings & body_state_t::WARN_OUTSIDE_CWV) ? ",1" : ",0";
  r += (b.warnings & body_state_t::WARN_DECELERATION) ? ",1" : ",0";
  for (const leg_state_t& l : legs) {
    r += ',';
    r += std::to_string(l.sub_phase);
    for (double v : l.foot_earth) num(v);
    for (double v : l.foot_body) num(v);
    num(l.d1);
    num(l.d2);
    num(l.theta);
  }
  r += ',' + std::to_string(b.tick) + ',' + std::to_string(b.mode);
  num(b.stability_margin);
  r += ',' + std::to_string(b.warnings) + '\n';
  return r;
}

// ---- the plant group (docs/trace_format.md "The plant group"): the physical plant's true pose, slip, tipping
std::string plant_header() {
  return ",plant_x,plant_y,plant_z,plant_roll,plant_pitch,plant_yaw,plant_max_slip,plant_tipped";
}

void append_plant_columns(std::string& r, const plant_state_t& p) {
  for (double v : p.position) r += ',', append_number(r, v);
  for (double v : p.euler) r += ',', append_number(r, v);
  r += ',';
  append_number(r, p.max_slip);
  r += p.tipped ? ",1" : ",0";
}

// ---- end of the plant group

TraceWriter::TraceWriter(const std::string& path, bool bus, bool law, bool plant, bool dyn)
    : path_(path), bus_(bus), law_(law), plant_(plant), dyn_(dyn) {
  f_ = std::fopen(path.c_str(), "wb");
  if (!f_) throw std::runtime_error(path + ": cannot write the trace: " + std::strerror(errno));
  buffer_.resize(1 << 20);
  std::setvbuf(f_, buffer_.data(), _IOFBF, buffer_.size());
  std::string h = trace_header(bus_, law_);
  if (plant_) h.insert(h.size() - 1, plant_header());
  if (dyn_) h.insert(h.size() - 1, dyn_header());  // the dyn group (dyn_group.cpp), last
  std::fwrite(h.data(), 1, h.size(), f_);
  pending_.reserve(kMaxPending);
  thread_ = std::thread([this] { run(); });
}

TraceWriter::~TraceWriter() {
  stop();
  if (f_) std::fclose(f_);
}

void TraceWriter::write(const body_state_t& body, const std::array<leg_state_t, 6>& legs) { push(body, legs, nullptr); }

void TraceWriter::write(const body_state_t& body, const std::array<leg_state_t, 6>& legs,
                        const std::array<leg_actuators_t, 6>& actuators) {
  push(body, legs, &actuators);
}

void TraceWriter::write(const body_state_t& body, const std::array<leg_state_t, 6>& legs,
                        const std::array<leg_actuators_t, 6>* actuators, const law_state_t* law,
                        const plant_state_t* plant, const dynamics_t* dyn) {
  push(body, legs, actuators, law, plant, dyn);
}

void TraceWriter::push(const body_state_t& body, const std::array<leg_state_t, 6>& legs,
                       const std::array<leg_actuators_t, 6>* actuators, const law_state_t* law,
                       const plant_state_t* plant, const dynamics_t* dyn) {
  std::unique_lock<std::mutex> lock(mutex_);
  room_.wait(lock, [this] { return pending_.size() < kMaxPending; });
  pending_.push_back(Row{body, legs});
  if (bus_) pending_bus_.push_back(actuators ? *actuators : std::array<leg_actuators_t, 6>{});
  if (law_) pending_law_.push_back(law ? *law : law_state_t{});
  if (plant_) pending_plant_.push_back(plant ? *plant : plant_state_t{});
  if (dyn_) pending_dyn_.push_back(dyn ? *dyn : dynamics_t{});
  // the thread is woken for a batch, not for every row (a wake-up is a system call or two)
  if (idle_ && pending_.size() >= kWakeBatch) {
    idle_ = false;
    lock.unlock();
    wake_.notify_one();
  }
}

void TraceWriter::run() {
  std::vector<Row> batch;
  std::vector<std::array<leg_actuators_t, 6>> batch_bus;
  std::vector<law_state_t> batch_law;
  std::vector<plant_state_t> batch_plant;
  std::vector<dynamics_t> batch_dyn;
  batch.reserve(kMaxPending);
  std::string row;
  bool sync = false;
  for (;;) {
    {
      std::unique_lock<std::mutex> lock(mutex_);
      if (pending_.empty() && !stopping_ && !flush_) {
        idle_ = true;
        wake_.wait(lock, [this] { return !pending_.empty() || stopping_ || flush_; });
        idle_ = false;
      }
      if (pending_.empty() && !flush_) return;  // stopping, and every row written
      batch.swap(pending_);
      batch_bus.swap(pending_bus_);
      batch_law.swap(pending_law_);
      batch_plant.swap(pending_plant_);
      batch_dyn.swap(pending_dyn_);
      sync = flush_;
      flush_ = false;
    }
    room_.notify_one();
    for (std::size_t i = 0; i < batch.size(); ++i) {
      row = trace_row(batch[i].body, batch[i].legs);
      if (bus_ || law_) {
        row.pop_back();  // the newline: the bus and law groups go before it
        if (bus_) append_bus_columns(row, batch_bus[i]);
        if (law_) append_law_columns(row, batch_law[i]);
        row += '\n';
      }
      if (plant_) {
        row.pop_back();
        append_plant_columns(row, batch_plant[i]);
        row += '\n';
      }
      if (dyn_) {
        row.pop_back();
        append_dyn_columns(row, batch_dyn[i]);
        row += '\n';
      }
      if (!error_.load()) std::fwrite(row.data(), 1, row.size(), f_);
    }
    batch.clear();
    batch_bus.clear();
    batch_law.clear();
    batch_plant.clear();
    batch_dyn.clear();
    if (sync) sync_to_disk();
  }
}

void TraceWriter::stop() {
  if (!thread_.joinable()) return;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  wake_.notify_one();
  thread_.join();
}

void TraceWriter::close() {
  stop();
  if (!f_) return;
  // the last rows are still in the buffer: a full disk found here is handled like one found at a
  // periodic flush (cut back to the last complete row, error() set for the recorder to report)
  sync_to_disk();
  if (error_.load()) {
    std::fclose(f_);
    f_ = nullptr;
    return;
  }
  const int rc = std::fclose(f_);
  f_ = nullptr;
  if (rc != 0) error_.store(errno ? errno : EIO);  // everything was flushed; the close itself failed
}

}  // namespace asv

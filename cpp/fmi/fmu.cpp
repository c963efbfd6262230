//! \file fmu.cpp
//! \brief The FMI 2.0 co-simulation unit of auvfunnel (docs/fmi.md): one shared library for
//! the three kinds of FMU that auvfunnel.fmi.export_fmu packs (plant, loop, controller), the
//! kind, the scenario and the variables read from the unit's resources (scenario.txt,
//! variables.txt), so that the library itself never changes with a scenario. Every FMI 2.0
//! function is exported; the model-exchange ones answer fmi2Error (a co-simulation unit).
//! Rollback (fmi2GetFMUstate / fmi2SetFMUstate) replays the unit's steps from its start with
//! the inputs each step had: the library is deterministic, so the replayed state is the state.
//! A state serializes as that record (the scenario's text, the inputs, the steps), so it can be
//! saved and set in another instance of the same unit. The experiment may start at any time:
//! the scenario's t = 0 is the unit's startTime.
#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <map>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "auvfunnel/closed_loop.hpp"
#include "auvfunnel/controller.hpp"
#include "auvfunnel/funnel.hpp"
#include "auvfunnel/trajectory.hpp"
#include "flat_scenario.hpp"
#include "fmi2Functions.h"

namespace {

using namespace auvfunnel;
using fmi::FlatScenario;

enum class Kind { plant, loop, controller };
enum class Phase { instantiated, initialization, stepping, terminated, failed };
enum class Causality { input, output, parameter };

struct Variable {
  fmi2ValueReference vr = 0;
  bool integer = false;
  Causality causality = Causality::output;
  std::string signal;  // the output/input signal, or the scenario key of a parameter
  std::size_t index = 0;
  std::string name;  // for messages
};

struct StepRecord {
  double t = 0.0, h = 0.0;
  std::vector<double> inputs;
};

// What fmi2GetFMUstate keeps: enough to rebuild the unit and replay its steps.
struct Snapshot {
  FlatScenario scenario;
  std::vector<double> inputs;
  std::vector<StepRecord> log;
  Phase phase = Phase::instantiated;
  double start = 0.0, stop = 0.0, time = 0.0;
  bool stop_defined = false;
};

struct Instance {
  std::string name;
  fmi2CallbackFunctions callbacks{};
  bool logging = false;
  Kind kind = Kind::loop;
  ControllerKind law = ControllerKind::nfrlc;
  bool thruster_inputs = false;
  FlatScenario resource;  // as packed
  FlatScenario scenario;  // with the parameters set
  std::vector<Variable> variables;
  std::map<fmi2ValueReference, std::size_t> by_vr;
  std::vector<std::size_t> inputs;  // indices into variables, in file order
  std::vector<double> input_values;
  std::vector<StepRecord> log;
  Phase phase = Phase::instantiated;
  double start = 0.0, stop = 0.0, time = 0.0;
  bool stop_defined = false;
  // The model.
  Scenario built;
  double period = 0.0;
  std::unique_ptr<ClosedLoop> loop;
  std::shared_ptr<BuiltinController> controller;
  std::unique_ptr<Vehicle> vehicle;  // the controller's saturation (3)
  std::unique_ptr<Funnel> funnel;
  Measurement measurement;
  Vector6 tau_out = Vector6::Zero();
  std::string discard_message;
  bool discarded = false;
};

// --------------------------------------------------------------------------------------------
// Logging

void log(Instance* c, fmi2Status status, const char* category, const std::string& message) {
  if (!c || !c->callbacks.logger) return;
  // Errors and discards always reach the logger; the rest only with logging on.
  if (!c->logging && status != fmi2Error && status != fmi2Discard && status != fmi2Fatal) return;
  // The message is the format itself ('%' doubled): right for printf-style loggers and for
  // the loggers that print the format as it is.
  std::string format;
  for (char ch : message) format += ch == '%' ? std::string("%%") : std::string(1, ch);
  c->callbacks.logger(c->callbacks.componentEnvironment, c->name.c_str(), status, category,
                      format.c_str());
}

fmi2Status fail(Instance* c, const std::string& message) {
  log(c, fmi2Error, "logStatusError", message);
  return fmi2Error;
}

std::string number(double v) {
  char buffer[40];
  std::snprintf(buffer, sizeof buffer, "%.17g", v);
  return buffer;
}

// --------------------------------------------------------------------------------------------
// Resources

std::string decode_uri(const char* uri) {
  std::string s = uri ? uri : "";
  if (s.compare(0, 16, "file://localhost") == 0)
    s = s.substr(16);
  else if (s.compare(0, 7, "file://") == 0)
    s = s.substr(7);
  else if (s.compare(0, 5, "file:") == 0)
    s = s.substr(5);
  std::string out;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s[i] == '%' && i + 2 < s.size()) {
      out += char(std::strtol(s.substr(i + 1, 2).c_str(), nullptr, 16));
      i += 2;
    } else {
      out += s[i];
    }
  }
  while (out.size() > 1 && out.back() == '/') out.pop_back();
  return out;
}

void read_variables(Instance& c, const std::string& text) {
  std::istringstream in(text);
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    if (line.empty() || line[0] == '#') continue;
    std::istringstream fields(line);
    Variable v;
    std::string type, causality;
    if (!(fields >> v.vr >> type >> causality >> v.signal >> v.index >> v.name))
      throw std::invalid_argument("variables.txt: line " + std::to_string(number) +
                                  ": expected 'vr type causality signal index name'");
    v.integer = type == "integer";
    if (causality == "input")
      v.causality = Causality::input;
    else if (causality == "output")
      v.causality = Causality::output;
    else if (causality == "parameter")
      v.causality = Causality::parameter;
    else
      throw std::invalid_argument("variables.txt: line " + std::to_string(number) +
                                  ": unknown causality " + causality);
    if (c.by_vr.count(v.vr))
      throw std::invalid_argument("variables.txt: value reference " + std::to_string(v.vr) +
                                  " is given twice");
    if (v.causality == Causality::parameter) c.scenario.number(v.signal, v.index);  // exists
    c.by_vr[v.vr] = c.variables.size();
    if (v.causality == Causality::input) c.inputs.push_back(c.variables.size());
    c.variables.push_back(v);
  }
  c.input_values.assign(c.inputs.size(), 0.0);
}

// --------------------------------------------------------------------------------------------
// The model

bool near_multiple(double value, double unit, long& n) {
  n = std::lround(value / unit);
  return n >= 1 && std::abs(value - double(n) * unit) <= 1e-9 * std::max(value, unit);
}

double input(const Instance& c, const std::string& signal, std::size_t index) {
  for (std::size_t k = 0; k < c.inputs.size(); ++k) {
    const Variable& v = c.variables[c.inputs[k]];
    if (v.signal == signal && v.index == index) return c.input_values[k];
  }
  return 0.0;
}

// Builds the model from the scenario with the parameters set (exitInitializationMode and
// every rollback). Throws std::invalid_argument / std::logic_error with the library's message.
void build(Instance& c) {
  Scenario s = c.scenario.scenario();
  if (!(s.control_period > 0.0))
    throw std::invalid_argument(
        "control_period: must be > 0 in an FMU (the unit's control period and default "
        "communication step), got " +
        number(s.control_period));
  if (!std::isfinite(c.start))
    throw std::invalid_argument("startTime: must be finite, got " + number(c.start));
  // the scenario's t = 0 is the experiment's start: it runs for stopTime - startTime
  if (c.stop_defined) s.duration = c.stop - c.start;
  s.weights.enabled = false;
  s.record_every = 1;
  s.record_every = int(std::max<long>(1, std::min<long>(s.steps(), 1000000000L)));
  c.period = s.control_period;
  c.loop.reset();
  c.controller.reset();
  c.discarded = false;
  c.discard_message.clear();
  c.tau_out.setZero();
  switch (c.kind) {
    case Kind::plant: {
      // The plant alone: the reference only has to satisfy Assumption 1 of the loop object.
      s.trajectory = ConstantTrajectory{s.q0};
      c.loop = std::make_unique<ClosedLoop>(s, std::make_shared<ExternalController>("fmu"));
      c.loop->start_external();
      break;
    }
    case Kind::loop:
      c.loop = std::make_unique<ClosedLoop>(s, c.law);
      break;
    case Kind::controller: {
      s.validate();
      c.controller = make_controller(c.law);
      c.controller->reset(s);
      c.vehicle = std::make_unique<Vehicle>(s.vehicle);
      c.funnel = std::make_unique<Funnel>(s.gains.funnel);
      c.measurement.q.setZero();
      c.measurement.nu.setZero();
      c.measurement.tau_applied_previous.setZero();
      c.measurement.period = s.control_period;
      c.measurement.has_velocity = s.measure_velocity;
      break;
    }
  }
  c.built = s;
  c.time = c.start;
}

// One doStep of the model from c.time over h with the present inputs (arguments checked).
fmi2Status advance(Instance& c, double h) {
  if (c.discarded) return fail(&c, "doStep: the run has ended (" + c.discard_message + ")");
  const double dt = c.built.dt;
  long n = 0;
  switch (c.kind) {
    case Kind::plant: {
      if (!near_multiple(h, c.period, n))
        return fail(&c, "doStep: the communication step " + number(h) +
                            " s is not a whole multiple of the unit's control_period " +
                            number(c.period) + " s (itself a multiple of h = dt = " + number(dt) +
                            " s)");
      for (long k = 0; k < n; ++k) {
        if (!c.loop->waiting())
          return fail(&c, "doStep: t = " + number(c.time) +
                              " s is past the end of the run (stopTime, or the scenario's "
                              "duration " +
                              number(c.built.duration) + " s)");
        Status status;
        if (c.thruster_inputs) {
          ThrusterVector f(c.loop->thrusters().size());
          for (int i = 0; i < f.size(); ++i) f(i) = input(c, "thrust_demand", std::size_t(i));
          status = c.loop->apply_thrusters(f);
        } else {
          Vector6 tau;
          for (int i = 0; i < 6; ++i) tau(i) = input(c, "tau", std::size_t(i));
          status = c.loop->apply(tau);
        }
        c.time = c.start + c.loop->time();
        if (status != Status::running && status != Status::finished) {
          c.discarded = true;
          c.discard_message = c.loop->status().message;
          log(&c, fmi2Discard, "logStatusDiscard", c.discard_message);
          return fmi2Discard;
        }
      }
      return fmi2OK;
    }
    case Kind::loop: {
      if (!near_multiple(h, dt, n))
        return fail(&c, "doStep: the communication step " + number(h) +
                            " s is not a whole multiple of the scenario's h = dt = " + number(dt) +
                            " s");
      if (c.loop->step_index() + n > c.loop->total_steps())
        return fail(&c, "doStep: a step to t = " + number(c.time + h) +
                            " s goes past the end of the run (stopTime, or the scenario's "
                            "duration " +
                            number(c.built.duration) + " s)");
      Status status = c.loop->run(n);
      // At the end: the final sample at t_n (funnel monitor, status finished).
      if (status == Status::running && c.loop->step_index() >= c.loop->total_steps())
        status = c.loop->run(1);
      c.time = c.start + c.loop->time();
      if (status != Status::running && status != Status::finished) {
        c.discarded = true;
        c.discard_message = c.loop->status().message;
        log(&c, fmi2Discard, "logStatusDiscard", c.discard_message);
        return fmi2Discard;
      }
      return fmi2OK;
    }
    case Kind::controller: {
      if (!near_multiple(h, c.period, n) || n != 1)
        return fail(&c, "doStep: the communication step " + number(h) +
                            " s must be the controller's control_period " + number(c.period) +
                            " s (one update of the law per step)");
      Measurement& m = c.measurement;
      m.t = c.time - c.start;  // the scenario's time
      for (int i = 0; i < 6; ++i) {
        m.q(i) = input(c, "q", std::size_t(i));
        m.nu(i) = m.has_velocity ? input(c, "nu", std::size_t(i)) : 0.0;
      }
      evaluate_trajectory(c.built.trajectory, m.t, m.desired);
      c.funnel->evaluate(m.t, m.funnel);
      try {
        const Vector6 tau = c.controller->update(m.t, m);
        if (!tau.allFinite()) throw std::runtime_error("the law returned a non-finite tau");
        m.tau_applied_previous = c.vehicle->saturate(tau);
        c.tau_out = tau;
      } catch (const std::exception& error) {
        c.discarded = true;
        c.discard_message = std::string("controller_error: ") + controller_name(c.law) +
                            " at t = " + number(m.t) + " s: " + error.what();
        log(&c, fmi2Discard, "logStatusDiscard", c.discard_message);
        return fmi2Discard;
      }
      c.time = c.start + (m.t + h);
      return fmi2OK;
    }
  }
  return fmi2Error;
}

// The latest sample of a sensor delivered by now (docs/spec.md §14: a sample reaches the loop
// at its arrival time): signal "sensor.<name>" (element i), "sensor.<name>.valid" (1/0) or
// "sensor.<name>.time" (its validity time; -1 before the first).
double sensor_output(const ClosedLoop& l, const std::string& signal, std::size_t i) {
  const std::string rest = signal.substr(7);
  const std::string name = rest.substr(0, rest.find('.'));
  const std::string field = rest.size() > name.size() ? rest.substr(name.size() + 1) : "";
  for (int j = 0; j < int(SensorId::count); ++j) {
    const SensorId id = SensorId(j);
    if (name != sensor_name(id)) continue;
    const SensorRecord& r = l.sensors().record(id);
    const double now = l.time() + 0.5 * l.scenario().dt;
    for (long k = r.size - 1; k >= 0; --k) {
      if (r.arrival[std::size_t(k)] > now) continue;
      if (field == "valid") return r.valid[std::size_t(k)] ? 1.0 : 0.0;
      if (field == "time") return r.t[std::size_t(k)];
      return r.value[std::size_t(k) * std::size_t(r.width) + i];
    }
    return field == "time" ? -1.0 : 0.0;
  }
  return 0.0;
}

double output(const Instance& c, const Variable& v) {
  const std::size_t i = v.index;
  if (c.kind == Kind::controller) {
    if (v.signal == "tau") return c.tau_out(int(i));
    return 0.0;
  }
  const ClosedLoop& l = *c.loop;
  const StateVector& s = l.state();
  const std::string& g = v.signal;
  if (g == "q") return s(int(i));
  if (g == "nu") return s(6 + int(i));
  if (g == "tau") return l.tau_previous()(int(i));
  if (g == "tau_applied")
    return l.thrusters().size() > 0 ? l.thrusters().wrench()(int(i))
                                    : l.vehicle().saturate(l.tau_previous())(int(i));
  if (g == "thrust") return l.thrusters().force()(int(i));
  if (g == "status") return double(int(l.status().status));
  if (g == "first_breach_time") return l.first_breach_time();
  if (g == "min_margin") return l.min_margin()(int(i));
  if (g.compare(0, 7, "sensor.") == 0) return sensor_output(l, g, i);
  if (g == "q_estimate") return l.uses_filter() ? l.navigation_filter().pose()(int(i)) : s(int(i));
  if (g == "min_margin_estimated") return l.min_margin_estimated()(int(i));
  DesiredState d;
  evaluate_trajectory(c.built.trajectory, l.time(), d);
  if (g == "q_d") return d.pose(int(i));
  const double e = s(int(i)) - d.pose(int(i));
  if (g == "e") return e;
  FunnelState f;
  Funnel(c.built.gains.funnel).evaluate(l.time(), f);
  if (g == "eta_lower") return f.lower(int(i));
  if (g == "eta_upper") return f.upper(int(i));
  if (g == "margin")  // docs/spec.md §6
    return std::min(f.upper(int(i)) - e, e - f.lower(int(i))) / (f.upper(int(i)) - f.lower(int(i)));
  return 0.0;
}

// Outputs before the model is built (initialization mode): the scenario's start.
double initial_output(const Instance& c, const Variable& v) {
  try {
    if (v.signal == "q") return c.scenario.number("q0", v.index);
    if (v.signal == "nu") return c.scenario.number("nu0", v.index);
  } catch (const std::exception&) {
  }
  return 0.0;
}

Instance* instance(fmi2Component c) { return static_cast<Instance*>(c); }

fmi2Status check_vrs(Instance* c, const fmi2ValueReference vr[], std::size_t nvr,
                     const char* function) {
  for (std::size_t k = 0; k < nvr; ++k)
    if (!c->by_vr.count(vr[k]))
      return fail(c, std::string(function) + ": unknown value reference " + std::to_string(vr[k]));
  return fmi2OK;
}

Snapshot snapshot(const Instance& c) {
  Snapshot s;
  s.scenario = c.scenario;
  s.inputs = c.input_values;
  s.log = c.log;
  s.phase = c.phase;
  s.start = c.start;
  s.stop = c.stop;
  s.time = c.time;
  s.stop_defined = c.stop_defined;
  return s;
}

// A serialized state: a header (the format, this unit's GUID and kind), then the Snapshot: the
// scenario as text, the phase and times, the inputs, and every step (t, h, its inputs). Numbers
// as their 8 bytes (a state is set on the same platform, as FMI 2.0 says).
constexpr char kStateFormat[] = "auvfunnel-fmu-state/1";

void put_bytes(std::string& out, const void* p, std::size_t n) {
  out.append(static_cast<const char*>(p), n);
}
void put_size(std::string& out, std::uint64_t v) { put_bytes(out, &v, sizeof v); }
void put_real(std::string& out, double v) { put_bytes(out, &v, sizeof v); }
void put_text(std::string& out, const std::string& text) {
  put_size(out, text.size());
  out += text;
}
void put_reals(std::string& out, const std::vector<double>& v) {
  put_size(out, v.size());
  for (double x : v) put_real(out, x);
}

std::string serialize(const Snapshot& s) {
  std::string out;
  put_text(out, kStateFormat);
  put_text(out, s.scenario.has("fmu.guid") ? s.scenario.word("fmu.guid") : "");
  put_text(out, s.scenario.text());
  put_size(out, std::uint64_t(s.phase));
  put_size(out, s.stop_defined ? 1 : 0);
  put_real(out, s.start);
  put_real(out, s.stop);
  put_real(out, s.time);
  put_reals(out, s.inputs);
  put_size(out, s.log.size());
  for (const StepRecord& r : s.log) {
    put_real(out, r.t);
    put_real(out, r.h);
    put_reals(out, r.inputs);
  }
  return out;
}

// Reads what serialize() wrote; std::invalid_argument for bytes that are not a state of this
// unit (another format, another GUID, truncated, inputs of another width).
class StateReader {
 public:
  explicit StateReader(const std::string& bytes) : bytes_(bytes) {}
  void get(void* p, std::size_t n) {
    if (n > bytes_.size() - at_)
      throw std::invalid_argument("the state is truncated (" + std::to_string(bytes_.size()) +
                                  " bytes)");
    std::memcpy(p, bytes_.data() + at_, n);
    at_ += n;
  }
  std::uint64_t size(std::uint64_t limit) {
    std::uint64_t v = 0;
    get(&v, sizeof v);
    if (v > limit)
      throw std::invalid_argument("not a serialized state of this unit (a length past its end)");
    return v;
  }
  double real() {
    double v = 0.0;
    get(&v, sizeof v);
    return v;
  }
  std::string text() {
    const std::uint64_t n = size(bytes_.size() - at_);
    std::string out = bytes_.substr(at_, std::size_t(n));
    at_ += std::size_t(n);
    return out;
  }
  std::vector<double> reals(std::size_t expected) {
    const std::uint64_t n = size(bytes_.size());
    if (n != expected)
      throw std::invalid_argument("the state has " + std::to_string(n) + " inputs, the unit " +
                                  std::to_string(expected));
    std::vector<double> out(n);
    for (double& v : out) v = real();
    return out;
  }
  bool done() const { return at_ == bytes_.size(); }

 private:
  const std::string& bytes_;
  std::size_t at_ = 0;
};

Snapshot deserialize(const Instance& c, const std::string& bytes) {
  StateReader in(bytes);
  if (in.text() != kStateFormat)
    throw std::invalid_argument(std::string("not a serialized state of this unit (format ") +
                                kStateFormat + " expected)");
  const std::string guid = in.text();
  if (guid != c.resource.word("fmu.guid"))
    throw std::invalid_argument("the state is of the unit " + guid + ", this unit is " +
                                c.resource.word("fmu.guid"));
  Snapshot s;
  s.scenario = FlatScenario::parse(in.text());
  const std::uint64_t phase = in.size(std::uint64_t(Phase::failed));
  s.phase = Phase(phase);
  s.stop_defined = in.size(1) != 0;
  s.start = in.real();
  s.stop = in.real();
  s.time = in.real();
  s.inputs = in.reals(c.inputs.size());
  const std::uint64_t steps = in.size(bytes.size());
  for (std::uint64_t k = 0; k < steps; ++k) {
    StepRecord r;
    r.t = in.real();
    r.h = in.real();
    r.inputs = in.reals(c.inputs.size());
    s.log.push_back(std::move(r));
  }
  if (!in.done()) throw std::invalid_argument("the state has bytes after its end");
  return s;
}

}  // namespace

// ----------------------------------------------------------------------------------------------
// The FMI 2.0 interface

extern "C" {

const char* fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char* fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t, const fmi2String[]) {
  if (!c) return fmi2Error;
  instance(c)->logging = loggingOn != fmi2False;
  return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation,
                              const fmi2CallbackFunctions* functions, fmi2Boolean,
                              fmi2Boolean loggingOn) {
  auto c = std::make_unique<Instance>();
  c->name = instanceName ? instanceName : "auvfunnel";
  if (functions) c->callbacks = *functions;
  c->logging = loggingOn != fmi2False;
  if (fmuType != fmi2CoSimulation) {
    fail(c.get(), "fmi2Instantiate: the unit is a co-simulation FMU (fmi2CoSimulation only)");
    return nullptr;
  }
  try {
    const std::string dir = decode_uri(fmuResourceLocation);
    if (dir.empty()) throw std::invalid_argument("no resource location given");
    c->resource = FlatScenario::parse(fmi::read_text_file(dir + "/scenario.txt"));
    c->scenario = c->resource;
    const std::string guid = c->resource.word("fmu.guid");
    if (!fmuGUID || guid != fmuGUID)
      throw std::invalid_argument("the GUID " + std::string(fmuGUID ? fmuGUID : "(none)") +
                                  " is not the resource's " + guid);
    const std::string kind = c->resource.word("fmu.kind");
    if (kind == "plant")
      c->kind = Kind::plant;
    else if (kind == "loop")
      c->kind = Kind::loop;
    else if (kind == "controller")
      c->kind = Kind::controller;
    else
      throw std::invalid_argument("fmu.kind: expected plant, loop or controller, got " + kind);
    if (c->kind != Kind::plant) c->law = controller_from_name(c->resource.word("fmu.controller"));
    c->thruster_inputs = c->kind == Kind::plant && c->resource.word("fmu.inputs") == "thrusters";
    read_variables(*c, fmi::read_text_file(dir + "/variables.txt"));
  } catch (const std::exception& error) {
    fail(c.get(), std::string("fmi2Instantiate: ") + error.what());
    return nullptr;
  }
  return c.release();
}

void fmi2FreeInstance(fmi2Component c) { delete instance(c); }

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
  (void)toleranceDefined;
  (void)tolerance;
  if (!c) return fmi2Error;
  Instance* x = instance(c);
  if (x->phase != Phase::instantiated)
    return fail(x, "fmi2SetupExperiment: only after fmi2Instantiate");
  x->start = startTime;
  x->stop_defined = stopTimeDefined != fmi2False;
  x->stop = stopTime;
  x->time = startTime;
  return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
  if (!c) return fmi2Error;
  Instance* x = instance(c);
  if (x->phase != Phase::instantiated)
    return fail(x, "fmi2EnterInitializationMode: only after fmi2Instantiate");
  x->phase = Phase::initialization;
  return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
  if (!c) return fmi2Error;
  Instance* x = instance(c);
  if (x->phase != Phase::initialization)
    return fail(x, "fmi2ExitInitializationMode: not in initialization mode");
  try {
    build(*x);
  } catch (const std::exception& error) {
    x->phase = Phase::failed;
    return fail(x, error.what());
  }
  x->phase = Phase::stepping;
  return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c) {
  if (!c) return fmi2Error;
  instance(c)->phase = Phase::terminated;
  return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c) {
  if (!c) return fmi2Error;
  Instance* x = instance(c);
  x->scenario = x->resource;
  x->input_values.assign(x->inputs.size(), 0.0);
  x->log.clear();
  x->loop.reset();
  x->controller.reset();
  x->phase = Phase::instantiated;
  x->start = x->stop = x->time = 0.0;
  x->stop_defined = false;
  x->discarded = false;
  x->tau_out.setZero();
  return fmi2OK;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       fmi2Real value[]) {
  if (!c) return fmi2Error;
  Instance* x = instance(c);
  if (nvr && (!vr || !value)) return fail(x, "fmi2GetReal: null arguments");
  if (check_vrs(x, vr, nvr, "fmi2GetReal") != fmi2OK) return fmi2Error;
  for (std::size_t k = 0; k < nvr; ++k) {
    const Variable& v = x->variables[x->by_vr[vr[k]]];
    if (v.integer) return fail(x, "fmi2GetReal: " + v.name + " is an Integer");
    if (v.causality == Causality::parameter)
      value[k] = x->scenario.number(v.signal, v.index);
    else if (v.causality == Causality::input)
      value[k] = x->input_values[std::size_t(
          std::find(x->inputs.begin(), x->inputs.end(), x->by_vr[vr[k]]) - x->inputs.begin())];
    else if (x->loop || x->controller)
      value[k] = output(*x, v);
    else
      value[k] = initial_output(*x, v);
  }
  return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Integer value[]) {
  if (!c) return fmi2Error;
  Instance* x = instance(c);
  if (nvr && (!vr || !value)) return fail(x, "fmi2GetInteger: null arguments");
  if (check_vrs(x, vr, nvr, "fmi2GetInteger") != fmi2OK) return fmi2Error;
  for (std::size_t k = 0; k < nvr; ++k) {
    const Variable& v = x->variables[x->by_vr[vr[k]]];
    if (!v.integer) return fail(x, "fmi2GetInteger: " + v.name + " is a Real");
    value[k] = x->loop ? fmi2Integer(output(*x, v)) : 0;
  }
  return fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference[], size_t nvr, fmi2Boolean[]) {
  if (!c) return fmi2Error;
  return nvr ? fail(instance(c), "fmi2GetBoolean: the unit has no Boolean variables") : fmi2OK;
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference[], size_t nvr, fmi2String[]) {
  if (!c) return fmi2Error;
  return nvr ? fail(instance(c), "fmi2GetString: the unit has no String variables") : fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       const fmi2Real value[]) {
  if (!c) return fmi2Error;
  Instance* x = instance(c);
  if (nvr && (!vr || !value)) return fail(x, "fmi2SetReal: null arguments");
  if (check_vrs(x, vr, nvr, "fmi2SetReal") != fmi2OK) return fmi2Error;
  for (std::size_t k = 0; k < nvr; ++k) {
    const std::size_t at = x->by_vr[vr[k]];
    const Variable& v = x->variables[at];
    if (v.integer) return fail(x, "fmi2SetReal: " + v.name + " is an Integer");
    if (v.causality == Causality::output)
      return fail(x, "fmi2SetReal: " + v.name + " is an output");
    if (v.causality == Causality::parameter) {
      if (x->phase != Phase::instantiated && x->phase != Phase::initialization)
        return fail(x, "fmi2SetReal: the parameter " + v.name +
                           " is fixed: set it before fmi2ExitInitializationMode");
      x->scenario.set_number(v.signal, v.index, value[k]);
      continue;
    }
    if (!std::isfinite(value[k]))
      return fail(x, "fmi2SetReal: the input " + v.name + " = " + number(value[k]) +
                         " is not finite (the previous value is kept)");
    x->input_values[std::size_t(std::find(x->inputs.begin(), x->inputs.end(), at) -
                                x->inputs.begin())] = value[k];
  }
  return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference[], size_t nvr,
                          const fmi2Integer[]) {
  if (!c) return fmi2Error;
  return nvr ? fail(instance(c), "fmi2SetInteger: the unit has no Integer inputs or parameters")
             : fmi2OK;
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference[], size_t nvr,
                          const fmi2Boolean[]) {
  if (!c) return fmi2Error;
  return nvr ? fail(instance(c), "fmi2SetBoolean: the unit has no Boolean variables") : fmi2OK;
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference[], size_t nvr,
                         const fmi2String[]) {
  if (!c) return fmi2Error;
  return nvr ? fail(instance(c), "fmi2SetString: the unit has no String variables") : fmi2OK;
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate* state) {
  if (!c || !state) return fmi2Error;
  Instance* x = instance(c);
  if (*state) {
    *static_cast<Snapshot*>(*state) = snapshot(*x);
  } else {
    *state = new Snapshot(snapshot(*x));
  }
  return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate state) {
  if (!c) return fmi2Error;
  Instance* x = instance(c);
  if (!state) return fail(x, "fmi2SetFMUstate: null state");
  const Snapshot& s = *static_cast<const Snapshot*>(state);
  x->scenario = s.scenario;
  x->start = s.start;
  x->stop = s.stop;
  x->stop_defined = s.stop_defined;
  x->phase = s.phase;
  x->log.clear();
  x->loop.reset();
  x->controller.reset();
  x->discarded = false;
  x->time = s.start;
  if (s.phase == Phase::stepping || s.phase == Phase::terminated) {
    // Replay: the unit's steps from its start with the inputs each one had.
    try {
      build(*x);
    } catch (const std::exception& error) {
      return fail(x, std::string("fmi2SetFMUstate: ") + error.what());
    }
    for (const StepRecord& r : s.log) {
      x->input_values = r.inputs;
      x->time = r.t;
      const fmi2Status status = advance(*x, r.h);
      x->log.push_back(r);
      if (status == fmi2Error) return fail(x, "fmi2SetFMUstate: the replay failed");
    }
  }
  x->input_values = s.inputs;
  x->time = s.time;
  return fmi2OK;
}

fmi2Status fmi2FreeFMUstate(fmi2Component, fmi2FMUstate* state) {
  if (state && *state) {
    delete static_cast<Snapshot*>(*state);
    *state = nullptr;
  }
  return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate state, size_t* size) {
  if (!c) return fmi2Error;
  if (!state || !size) return fail(instance(c), "fmi2SerializedFMUstateSize: null arguments");
  *size = serialize(*static_cast<const Snapshot*>(state)).size();
  return fmi2OK;
}
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate state, fmi2Byte bytes[],
                                 size_t size) {
  if (!c) return fmi2Error;
  if (!state || !bytes) return fail(instance(c), "fmi2SerializeFMUstate: null arguments");
  const std::string out = serialize(*static_cast<const Snapshot*>(state));
  if (size < out.size())
    return fail(instance(c), "fmi2SerializeFMUstate: the buffer holds " + std::to_string(size) +
                                 " bytes, the state needs " + std::to_string(out.size()) +
                                 " (fmi2SerializedFMUstateSize)");
  std::memcpy(bytes, out.data(), out.size());
  return fmi2OK;
}
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte bytes[], size_t size,
                                   fmi2FMUstate* state) {
  if (!c) return fmi2Error;
  Instance* x = instance(c);
  if (!state || (size && !bytes)) return fail(x, "fmi2DeSerializeFMUstate: null arguments");
  try {
    Snapshot s = deserialize(*x, std::string(bytes, size));
    if (*state)
      *static_cast<Snapshot*>(*state) = std::move(s);
    else
      *state = new Snapshot(std::move(s));
  } catch (const std::exception& error) {
    return fail(x, std::string("fmi2DeSerializeFMUstate: ") + error.what());
  }
  return fmi2OK;
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference[], size_t,
                                        const fmi2ValueReference[], size_t, const fmi2Real[],
                                        fmi2Real[]) {
  return fail(instance(c),
              "fmi2GetDirectionalDerivative: not supported "
              "(providesDirectionalDerivative = false)");
}

// Model exchange: not this unit's type.
fmi2Status fmi2EnterEventMode(fmi2Component c) {
  return fail(instance(c), "fmi2EnterEventMode: a co-simulation unit (no model exchange)");
}
fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo*) {
  return fail(instance(c), "fmi2NewDiscreteStates: a co-simulation unit (no model exchange)");
}
fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) {
  return fail(instance(c), "fmi2EnterContinuousTimeMode: a co-simulation unit (no model exchange)");
}
fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean, fmi2Boolean*, fmi2Boolean*) {
  return fail(instance(c), "fmi2CompletedIntegratorStep: a co-simulation unit (no model exchange)");
}
fmi2Status fmi2SetTime(fmi2Component c, fmi2Real) {
  return fail(instance(c), "fmi2SetTime: a co-simulation unit (no model exchange)");
}
fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real[], size_t) {
  return fail(instance(c), "fmi2SetContinuousStates: a co-simulation unit (no model exchange)");
}
fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real[], size_t) {
  return fail(instance(c), "fmi2GetDerivatives: a co-simulation unit (no model exchange)");
}
fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real[], size_t) {
  return fail(instance(c), "fmi2GetEventIndicators: a co-simulation unit (no model exchange)");
}
fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real[], size_t) {
  return fail(instance(c), "fmi2GetContinuousStates: a co-simulation unit (no model exchange)");
}
fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real[], size_t) {
  return fail(instance(c),
              "fmi2GetNominalsOfContinuousStates: a co-simulation unit (no model exchange)");
}

// Co-simulation.
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference[], size_t,
                                       const fmi2Integer[], const fmi2Real[]) {
  return fail(instance(c),
              "fmi2SetRealInputDerivatives: not supported (canInterpolateInputs = false: inputs "
              "are held over a step)");
}
fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference[], size_t,
                                        const fmi2Integer[], fmi2Real[]) {
  return fail(instance(c),
              "fmi2GetRealOutputDerivatives: not supported (maxOutputDerivativeOrder = 0)");
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize, fmi2Boolean) {
  if (!c) return fmi2Error;
  Instance* x = instance(c);
  if (x->phase != Phase::stepping)
    return fail(x,
                "fmi2DoStep: call fmi2ExitInitializationMode first (or the unit has "
                "terminated or failed)");
  if (!(communicationStepSize > 0.0))
    return fail(
        x, "fmi2DoStep: the communication step must be > 0, got " + number(communicationStepSize));
  if (std::abs(currentCommunicationPoint - x->time) > 1e-9 * std::max(1.0, std::abs(x->time)))
    return fail(x, "fmi2DoStep: the communication point " + number(currentCommunicationPoint) +
                       " s is not the unit's time " + number(x->time) +
                       " s (roll back with fmi2SetFMUstate)");
  x->time = currentCommunicationPoint;
  StepRecord record{currentCommunicationPoint, communicationStepSize, x->input_values};
  const fmi2Status status = advance(*x, communicationStepSize);
  if (status != fmi2Error) x->log.push_back(std::move(record));
  return status;
}

fmi2Status fmi2CancelStep(fmi2Component c) {
  return fail(instance(c), "fmi2CancelStep: not supported (doStep is never asynchronous)");
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status* value) {
  if (!c || !value) return fmi2Error;
  if (s == fmi2DoStepStatus) {
    *value = instance(c)->discarded ? fmi2Discard : fmi2OK;
    return fmi2OK;
  }
  return fmi2Discard;
}
fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real* value) {
  if (!c || !value) return fmi2Error;
  if (s == fmi2LastSuccessfulTime) {
    *value = instance(c)->time;
    return fmi2OK;
  }
  return fmi2Discard;
}
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind, fmi2Integer*) {
  return c ? fmi2Discard : fmi2Error;
}
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean* value) {
  if (!c || !value) return fmi2Error;
  if (s == fmi2Terminated) {
    *value = instance(c)->discarded ? fmi2True : fmi2False;
    return fmi2OK;
  }
  return fmi2Discard;
}
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String* value) {
  if (!c || !value) return fmi2Error;
  if (s == fmi2PendingStatus) {
    *value = "";
    return fmi2OK;
  }
  return fmi2Discard;
}

}  // extern "C"

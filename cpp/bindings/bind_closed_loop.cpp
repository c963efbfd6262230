#include "auvfunnel/closed_loop.hpp"
#include "bind_helpers.hpp"

namespace auvfunnel::bindings {

namespace {

std::shared_ptr<Controller> to_controller(const py::object& controller) {
  if (py::isinstance<py::str>(controller))
    return make_controller(controller_from_name(controller.cast<std::string>()));
  if (py::isinstance<ControllerKind>(controller))
    return make_controller(controller.cast<ControllerKind>());
  if (py::isinstance<Controller>(controller)) return controller.cast<std::shared_ptr<Controller>>();
  throw py::type_error(
      "controller: expected a name ('nfrlc', 'ppc_mnn', 'nppofc', 'pd'), a ControllerKind or an "
      "auvfunnel.Controller instance, got " +
      std::string(py::str(py::type::of(controller).attr("__name__"))));
}

py::dict funnel_dict(const FunnelState& f) {
  py::dict d;
  d["eta"] = f.eta;
  d["eta_dot"] = f.eta_dot;
  d["eta_ddot"] = f.eta_ddot;
  d["eta_lower"] = f.lower;
  d["eta_lower_dot"] = f.lower_dot;
  d["eta_lower_ddot"] = f.lower_ddot;
  d["eta_upper"] = f.upper;
  d["eta_upper_dot"] = f.upper_dot;
  d["eta_upper_ddot"] = f.upper_ddot;
  return d;
}

py::dict stage_dict(const ClosedLoop& loop, const StageSignals& s, const StateVector& ds, bool ok) {
  py::dict d;
  d["ok"] = ok;
  d["q_d"] = s.desired.pose;
  d["q_d_dot"] = s.desired.velocity;
  d["q_d_ddot"] = s.desired.acceleration;
  d["funnel"] = funnel_dict(s.funnel);
  d["e"] = s.e;
  d["z"] = s.transform.z;
  d["breach"] = s.breach_axis >= 0;
  d["breach_axis"] = s.breach_axis;
  if (!ok) return d;
  const Vector6 q = s.q_measured;
  d["epsilon"] = s.transform.epsilon;
  d["T"] = s.transform.T;
  d["Psi"] = s.transform.Psi;
  d["D_frak"] = Matrix6(s.transform.T.asDiagonal() * kinematics_matrix(q));
  d["kappa"] = s.kappa;
  d["epsilon_dot_hat"] = s.epsilon_dot_hat;
  d["filtered_error_hat"] = s.filtered_error_hat;
  d["nu_hat"] = s.nu_hat;
  d["x_hat"] = s.x_hat;
  d["xi"] = s.actor.xi;
  d["sigma"] = s.actor.sigma;
  d["sigma_prime"] = ActorNetwork::sigma_prime(s.actor);
  d["actor_output"] = s.actor.output;
  d["sigma_f"] = s.critic.sigma_f;
  d["critic_output"] = s.critic.output;
  d["reinforcement"] = s.reinforcement;
  d["rho"] = s.rho;
  d["H"] = s.H;
  d["hbar"] = s.hbar;
  d["tau"] = s.tau;
  d["tau_s"] = s.tau_applied;
  d["disturbance"] = s.disturbance;
  d["epsilon_dot_true"] = s.epsilon_dot_true;
  d["observer_error"] = s.observer_error;
  d["W_dot"] = OutputWeights(Eigen::Map<const OutputWeights>(ds.data() + layout::W));
  d["V_dot"] = InputWeights(Eigen::Map<const InputWeights>(ds.data() + layout::V));
  d["F_dot"] = CriticWeights(Eigen::Map<const CriticWeights>(ds.data() + layout::F));
  d["p_dot"] = Vector6(ds.segment<6>(layout::p_hat));
  d["l1_dot"] = Vector6(ds.segment<6>(layout::l1));
  d["l2_dot"] = Vector6(ds.segment<6>(layout::l2));
  d["q_dot"] = Vector6(ds.segment<6>(layout::q));
  d["nu_dot"] = Vector6(ds.segment<6>(layout::nu));
  d["derivative"] = to_numpy(ds.data(), layout::size, 1);
  (void)loop;
  return d;
}

// The recorded rows of a ClosedLoop `loop` as numpy arrays (rows x width, 1-D for width 1):
// copies, or (copy = false) views of its recorder that keep the loop alive (rows once written
// never change). Copies are allocated with the GIL and filled without it (sweeps run many loops
// on threads).
struct RecordedArrays {
  RecordedArrays(const py::object& loop, bool copy)
      : recorder(loop.cast<const ClosedLoop&>().recorder()),
        owner(copy ? py::object(py::none()) : loop) {}
  const Recorder& recorder;
  py::object owner;  // None: copies
  std::vector<py::array_t<double>> arrays;
  std::vector<std::pair<const double*, py::ssize_t>> sources;  // (data, number of doubles)

  // (matrix: rows x width even for width 1)
  void add(const double* data, py::ssize_t rows, py::ssize_t width, bool matrix = false) {
    const bool two_dimensional = matrix || width != 1;
    std::vector<py::ssize_t> shape{rows};
    if (two_dimensional) shape.push_back(width);
    if (owner.is_none()) {
      arrays.emplace_back(shape);
      sources.emplace_back(data, rows * width);
    } else {
      std::vector<py::ssize_t> strides{py::ssize_t(sizeof(double)) * width};
      if (two_dimensional) strides.push_back(py::ssize_t(sizeof(double)));
      arrays.emplace_back(shape, strides, data, owner);
    }
  }
  void fill() {
    if (sources.empty()) return;
    std::vector<double*> targets;
    for (auto& a : arrays) targets.push_back(a.mutable_data());
    py::gil_scoped_release release;
    for (std::size_t k = 0; k < sources.size(); ++k)
      std::copy(sources[k].first, sources[k].first + sources[k].second, targets[k]);
  }
};

py::dict signals_dict(const py::object& loop, bool copy) {
  RecordedArrays recorded(loop, copy);
  const Recorder& r = recorded.recorder;
  for (int c = 0; c < kChannelCount; ++c)
    recorded.add(r.channel(Channel(c)), r.rows(), channel_width(Channel(c)));
  recorded.fill();
  const int thrusters = r.thrusters();
  if (thrusters > 0)
    for (int k = 0; k < 3; ++k) recorded.add(r.thruster_table(k), r.rows(), thrusters, true);
  recorded.fill();
  py::dict d;
  for (int c = 0; c < kChannelCount; ++c)
    d[channel_name(Channel(c))] = recorded.arrays[std::size_t(c)];
  if (thrusters > 0)
    for (int k = 0; k < 3; ++k)
      d[thruster_table_name(k)] = recorded.arrays[std::size_t(kChannelCount + k)];
  return d;
}

py::dict weights_dict(const py::object& loop, bool copy) {
  RecordedArrays recorded(loop, copy);
  const Recorder& r = recorded.recorder;
  recorded.add(r.weight_times(), r.weight_rows(), 1);
  recorded.add(r.weights_W(), r.weight_rows(), r.w_width(), true);
  recorded.add(r.weights_V(), r.weight_rows(), r.v_width(), true);
  recorded.fill();
  py::dict d;
  d["t"] = recorded.arrays[0];
  d["W"] = recorded.arrays[1];
  d["V"] = recorded.arrays[2];
  return d;
}

}  // namespace

void bind_closed_loop(py::module_& m) {
  py::enum_<Status>(m, "Status", "How a run ended.")
      .value("running", Status::running, "Not finished yet.")
      .value("finished", Status::finished, "Reached the duration.")
      .value("funnel_breach", Status::funnel_breach, "An error reached its enforced funnel.")
      .value("diverged", Status::diverged, "Non-finite state, or weights/observer above bounds.")
      .value("singular_attitude", Status::singular_attitude, "|cos theta| < 1e-6.")
      .value("controller_error", Status::controller_error,
             "A user controller raised, or returned a non-finite tau or a wrong shape.")
      .value("navigation_failed", Status::navigation_failed,
             "The navigation filter's covariance stopped being finite or positive definite.");

  m.def(
      "signal_names",
      [] {
        py::tuple names(kChannelCount);
        for (int c = 0; c < kChannelCount; ++c) names[c] = channel_name(Channel(c));
        return names;
      },
      "Names of the recorded signals (docs/spec.md §5), in the recorder's order.");

  py::class_<StatusInfo>(m, "StatusInfo", "The status of a run with where and why.")
      .def(py::init<>(), "A running status.")
      .def_readwrite("status", &StatusInfo::status, "The Status.")
      .def_readwrite("time", &StatusInfo::time, "When [s].")
      .def_readwrite("axis", &StatusInfo::axis, "Axis 0..5 involved, or -1.")
      .def_readwrite("value", &StatusInfo::value, "The offending value.")
      .def_readwrite("message", &StatusInfo::message, "A message a user can act on.")
      .def("__repr__", [](const StatusInfo& s) {
        return std::string("StatusInfo(") + status_name(s.status) +
               ", t=" + detail::format_number(s.time) + ", axis=" + std::to_string(s.axis) + ", '" +
               s.message + "')";
      });

  py::class_<MonitorSettings> mo(m, "MonitorSettings",
                                 "Runtime monitors ending a run as diverged.");
  mo.def(py::init<>(),
         "Defaults: both off (inf); a run then ends as diverged only on a non-finite state.");
  mo.def_readwrite("max_weight_norm", &MonitorSettings::max_weight_norm,
                   "Bound on ||W||_F, ||V||_F, ||F||_F (inf = off).");
  mo.def_readwrite("max_observer_rate", &MonitorSettings::max_observer_rate,
                   "Bound on |l2/k_o|_inf (inf = off).");
  mo.def("validate", &MonitorSettings::validate, "Raise ValueError naming the invalid field.");
  add_repr(mo, "MonitorSettings");

  py::class_<WeightRecording> wr(m, "WeightRecording", "Which weights are recorded and how often.");
  wr.def(py::init<>(), "All of W and V every 100 steps.");
  wr.def_readwrite("enabled", &WeightRecording::enabled, "Record W_hat and V_hat at all.");
  wr.def_readwrite("every", &WeightRecording::every, "Steps between weight samples (>= 1).");
  wr.def_readwrite("w_entries", &WeightRecording::w_entries,
                   "Entries of vec(W) (column-major, 0..41); empty = all.");
  wr.def_readwrite("v_entries", &WeightRecording::v_entries,
                   "Entries of vec(V) (column-major, 0..473); empty = all.");
  wr.def("validate", &WeightRecording::validate, "Raise ValueError naming the invalid field.");
  add_repr(wr, "WeightRecording");

  py::class_<Scenario> sc(
      m, "Scenario",
      "Everything that defines one run. Defaults: the paper's Scenario 1 "
      "on the docs/spec.md §1 benchmark (vehicle pe1999, helix, docs/spec.md §1.2 disturbance).");
  sc.def(py::init<>(), "Scenario 1.");
  sc.def_readwrite("vehicle", &Scenario::vehicle, "VehicleParameters of the true plant.");
  sc.def_readwrite("environment", &Scenario::environment, "EnvironmentParameters.");
  sc.def_property(
      "trajectory",
      [](py::object self) {
        Scenario& s = self.cast<Scenario&>();
        return std::visit(
            [&](auto& tr) {
              return py::cast(&tr, py::return_value_policy::reference_internal, self);
            },
            s.trajectory);
      },
      [](Scenario& s, const py::object& value) {
        if (py::isinstance<HelixTrajectory>(value))
          s.trajectory = value.cast<HelixTrajectory>();
        else if (py::isinstance<ConstantTrajectory>(value))
          s.trajectory = value.cast<ConstantTrajectory>();
        else if (py::isinstance<SinusoidTrajectory>(value))
          s.trajectory = value.cast<SinusoidTrajectory>();
        else if (py::isinstance<TableTrajectory>(value))
          s.trajectory = value.cast<TableTrajectory>();
        else
          throw py::type_error(
              "trajectory: expected a HelixTrajectory, ConstantTrajectory, "
              "SinusoidTrajectory or TableTrajectory");
      },
      "The desired trajectory (Helix, Constant, Sinusoid or Table).");
  sc.def_readwrite("gains", &Scenario::gains, "ControllerGains.");
  eigen_field(sc, "q0", &Scenario::q0, "q(0) [m, rad].");
  eigen_field(sc, "nu0", &Scenario::nu0, "nu(0) [m/s, rad/s].");
  sc.def_readwrite("duration", &Scenario::duration, "Run length [s].");
  sc.def_readwrite("dt", &Scenario::dt, "RK4 step h [s].");
  sc.def_readwrite("record_every", &Scenario::record_every, "Steps between recorded samples.");
  sc.def_readwrite("control_period", &Scenario::control_period,
                   "T_c of the digital loop, a whole multiple of dt [s]; 0 = continuous (built-in "
                   "laws at every RK4 stage; user controllers every dt).");
  sc.def_readwrite("measurement_delay", &Scenario::measurement_delay,
                   "Age of the measurement at t_k (pose of t_k - delay), a whole multiple of dt "
                   "[s]; needs control_period > 0 with a built-in controller.");
  sc.def_readwrite("measure_velocity", &Scenario::measure_velocity,
                   "Give controllers the body velocity (Measurement.nu); off = output feedback.");
  sc.def_readwrite("allocation", &Scenario::allocation,
                   "AllocationSettings: how tau is shared among the vehicle's thrusters.");
  sc.def_readwrite("weights", &Scenario::weights, "WeightRecording.");
  sc.def_readwrite("monitors", &Scenario::monitors, "MonitorSettings.");
  sc.def_readwrite("sensors", &Scenario::sensors,
                   "SensorSuite of the vehicle (docs/spec.md §14); all off by default.");
  sc.def_property(
      "navigation", [](const Scenario& s) { return s.navigation; },
      [](Scenario& s, const py::object& value) {
        if (py::isinstance<py::str>(value)) {
          const std::string name = value.cast<std::string>();
          if (name == "truth")
            s.navigation = Navigation::truth;
          else if (name == "filter")
            s.navigation = Navigation::filter;
          else
            throw py::value_error("navigation: expected 'truth' or 'filter', got '" + name + "'");
        } else {
          s.navigation = value.cast<Navigation>();
        }
      },
      "What the controller reads: Navigation.truth (the pose, default) or Navigation.filter "
      "(the navigation filter's estimate, docs/spec.md §15); the names are accepted too.");
  sc.def_readwrite("filter", &Scenario::filter,
                   "NavigationFilterParameters (used with navigation = 'filter').");
  sc.def("validate", &Scenario::validate, "Raise ValueError naming the invalid field.");
  sc.def("steps", &Scenario::steps, "Number of RK4 steps, round(duration/dt).");
  sc.def("__copy__", [](const Scenario& s) { return Scenario(s); }, "A copy.");
  sc.def(
      "__deepcopy__", [](const Scenario& s, py::dict) { return Scenario(s); }, py::arg("memo"),
      "A deep copy.");
  sc.def("copy", [](const Scenario& s) { return Scenario(s); }, "A deep copy of the scenario.");
  // File formats live in Python: the package registers its functions here at import
  // (_register_scenario_files); the core imports nothing of the Python package.
  // (held in a dict that is never freed: no Python object is destroyed after the interpreter)
  static py::dict* scenario_files = nullptr;
  auto scenarios = [](const char* name) -> py::object {
    if (scenario_files == nullptr)
      throw std::runtime_error(std::string("Scenario.") + name +
                               ": the file functions are registered by the auvfunnel package "
                               "(import auvfunnel)");
    return (*scenario_files)[name];
  };
  m.def(
      "_register_scenario_files",
      [](py::dict functions) {
        for (const char* key :
             {"scenario_to_dict", "scenario_from_dict", "save_scenario", "load_scenario"})
          if (!functions.contains(key))
            throw std::invalid_argument(std::string("_register_scenario_files: missing ") + key);
        if (scenario_files == nullptr) scenario_files = new py::dict();
        *scenario_files = functions;
      },
      py::arg("functions"),
      "Called once by auvfunnel at import: the Python functions behind Scenario.to_dict, "
      "from_dict, to_toml and from_toml (dict keys scenario_to_dict, scenario_from_dict, "
      "save_scenario, load_scenario).");
  sc.def(
      "to_dict", [scenarios](py::object self) { return scenarios("scenario_to_dict")(self); },
      "The scenario as a nested dict of plain numbers and lists (exact round trip).");
  sc.def_static(
      "from_dict",
      [scenarios](py::object data, bool partial) {
        return scenarios("scenario_from_dict")(data, py::none(), partial);
      },
      py::arg("data"), py::arg("partial") = true,
      "Build a Scenario from a dict; unknown keys and bad values raise ValueError naming the key "
      "(partial=False also refuses missing keys).");
  sc.def(
      "to_toml",
      [scenarios](py::object self, py::object path) { scenarios("save_scenario")(self, path); },
      py::arg("path"), "Write the scenario to a TOML file atomically (exact round trip).");
  sc.def_static(
      "from_toml",
      [scenarios](py::object path, bool partial) {
        return scenarios("load_scenario")(path, partial);
      },
      py::arg("path"), py::arg("partial") = false,
      "Read a scenario TOML file (ValueError naming a bad, unknown or missing key; partial=True "
      "accepts files listing only what differs from Scenario 1).");
  m.def("_paper_scenario", &paper_scenario, py::arg("number"),
        "The paper's Scenario 1 or 2 (docs/spec.md §1-2).");

  py::class_<ClosedLoop>(
      m, "ClosedLoop",
      "Plant + controller as one ODE (docs/spec.md §3), RK4 at dt, recording every "
      "signal of docs/spec.md §5. One object must not be stepped from two threads at "
      "once (RuntimeError); distinct objects run in parallel.")
      .def(py::init([](const Scenario& s, const py::object& controller) {
             std::shared_ptr<Controller> c = to_controller(controller);
             // validation and the preallocated recorder need no Python: without the GIL (a
             // Python controller's reset() takes it back)
             py::gil_scoped_release release;
             return std::make_unique<ClosedLoop>(s, std::move(c));
           }),
           py::arg("scenario"), py::arg("controller") = "nfrlc", py::keep_alive<1, 3>(),
           "Validate the scenario and refuse initial errors outside the funnel (ValueError); "
           "controller: a name, a ControllerKind or a Controller instance (reset() is called "
           "here; the loop keeps it alive).")
      .def("step", &ClosedLoop::step, py::call_guard<py::gil_scoped_release>(),
           "One RK4 step; returns the Status afterwards.")
      .def("run", &ClosedLoop::run, py::arg("steps") = -1, py::call_guard<py::gil_scoped_release>(),
           "Up to `steps` steps (all when negative) or until the run ends; GIL released.")
      .def_property_readonly("status", &ClosedLoop::status, "StatusInfo of the run.")
      .def_property_readonly("time", &ClosedLoop::time, "Current time [s].")
      .def_property_readonly("step_index", &ClosedLoop::step_index, "Steps taken.")
      .def_property_readonly("total_steps", &ClosedLoop::total_steps, "Steps of the whole run.")
      .def_property_readonly(
          "state", [](const ClosedLoop& l) { return to_numpy(l.state().data(), layout::size, 1); },
          "The 618-number closed-loop state s (copy).")
      .def_property_readonly("tau_previous", &ClosedLoop::tau_previous,
                             "Commanded tau of stage 1 of the last step.")
      .def_property_readonly("min_margin", &ClosedLoop::min_margin,
                             "Minimum normalised funnel margin per axis over all steps.")
      .def_property_readonly("first_breach_time", &ClosedLoop::first_breach_time,
                             "First time a funnel was left, or -1.")
      .def_property_readonly("wall_time", &ClosedLoop::wall_time, "Seconds spent running.")
      .def_property_readonly(
          "controller", [](const ClosedLoop& l) { return l.controller_ptr(); },
          "The Controller object of the loop.")
      .def_property_readonly(
          "controller_name", [](const ClosedLoop& l) { return l.controller().name(); },
          "The controller's name ('nfrlc', ... or a user controller's name()).")
      .def_property_readonly("digital", &ClosedLoop::digital,
                             "True when the digital loop runs (user controller or control_period > "
                             "0).")
      .def_property_readonly("control_period", &ClosedLoop::control_period,
                             "T_c of the digital loop (dt for a user controller with "
                             "control_period 0; 0 when continuous) [s].")
      .def_property_readonly("scenario", &ClosedLoop::scenario, "A copy of the scenario.")
      .def("start_external", &ClosedLoop::start_external, py::call_guard<py::gil_scoped_release>(),
           "External driving (an agent in place of the controller): run the first step's start "
           "and wait at t = 0 with measurement ready; returns the Status.")
      .def(
          "apply",
          [](ClosedLoop& l, const py::object& tau) {
            const Vector6 command = to_eigen<Vector6>(tau, "tau");
            py::gil_scoped_release release;
            return l.apply(command);
          },
          py::arg("tau"),
          "Hold tau (N, N m, before the saturation) over one control period, integrate to the "
          "next sample and wait there; returns the Status (RuntimeError when not waiting).")
      .def(
          "apply_thrusters",
          [](ClosedLoop& l, const Eigen::VectorXd& forces) {
            const ThrusterVector f = thruster_vector_from(forces, "forces");
            py::gil_scoped_release release;
            return l.apply_thrusters(f);
          },
          py::arg("forces"),
          "As apply() with thruster force demands (n,) [N] in place of tau (clipped to each "
          "thruster's limits); ValueError without thrusters, for a wrong length or non-finite "
          "entries.")
      .def_property_readonly(
          "thruster_allocation_matrix",
          [](const ClosedLoop& l) {
            return l.thrusters().size() ? Eigen::MatrixXd(l.thrusters().allocator().matrix())
                                        : Eigen::MatrixXd(6, 0);
          },
          "B (6 x n) of the vehicle's thrusters ((6, 0) without).")
      .def_property_readonly("waiting", &ClosedLoop::waiting,
                             "True while the loop waits at a sample for apply().")
      .def_property_readonly(
          "measurement", [](const ClosedLoop& l) { return l.measurement(); },
          "The Measurement of the present sample (external driving) or of the last update "
          "(a copy).")
      .def_property_readonly("min_margin_estimated", &ClosedLoop::min_margin_estimated,
                             "Minimum normalised margin of the estimated error per axis "
                             "(navigation = 'filter'; +inf otherwise).")
      .def_property_readonly("first_breach_time_estimated",
                             &ClosedLoop::first_breach_time_estimated,
                             "First time the estimated error left the funnel, or -1.")
      .def_property_readonly("uses_filter", &ClosedLoop::uses_filter,
                             "True when the controller reads the navigation filter's estimate.")
      .def(
          "sensor_samples",
          [](const ClosedLoop& l, const std::string& name) {
            for (int j = 0; j < kSensorCount; ++j) {
              if (name != sensor_name(SensorId(j))) continue;
              const SensorRecord& r = l.sensors().record(SensorId(j));
              const py::ssize_t n = r.size;
              py::array_t<bool> valid(n);
              for (py::ssize_t k = 0; k < n; ++k)
                valid.mutable_at(k) = r.valid[std::size_t(k)] != 0;
              py::array_t<double> values({n, py::ssize_t(sensor_width(SensorId(j)))});
              if (n)
                std::copy(r.value.data(), r.value.data() + n * values.shape(1),
                          values.mutable_data());
              return py::make_tuple(to_numpy(r.t.data(), n, 1), to_numpy(r.arrival.data(), n, 1),
                                    values, valid);
            }
            throw py::value_error("sensor_samples: unknown sensor '" + name +
                                  "' (imu, ahrs, dvl, depth, usbl)");
          },
          py::arg("name"),
          "The recorded samples of one sensor: (t validity times, arrival times, values "
          "(n x width; imu: gyro then accel, sensor frame), valid flags) (docs/spec.md §14).")
      .def(
          "navigation",
          [](const ClosedLoop& l) {
            py::dict d;
            const NavigationRecord& r = l.navigation_record();
            d["q_estimate"] = to_numpy(r.q_estimate.data(), r.rows, 6);
            d["nu_estimate"] = to_numpy(r.nu_estimate.data(), r.rows, 6);
            d["estimate_std"] =
                to_numpy(r.estimate_std.data(), r.rows, NavigationFilter::kErrorSize);
            d["e_estimated"] = to_numpy(r.e_estimated.data(), r.rows, 6);
            d["navigation_error"] =
                to_numpy(r.navigation_error.data(), r.rows, NavigationFilter::kErrorSize);
            d["nees"] = to_numpy(r.nees.data(), r.rows, 1);
            const NavigationFilter& f = l.navigation_filter();
            d["initial_state"] = to_numpy(f.initial_state().data(),
                                          int(NavigationFilter::Nominal::SizeAtCompileTime), 1);
            d["nees_degrees_of_freedom"] = f.nees_degrees_of_freedom();
            py::dict innovations, rejected;
            for (int j = 1; j < kSensorCount; ++j) {
              innovations[sensor_name(SensorId(j))] = innovation_dict(f.innovations(SensorId(j)));
              rejected[sensor_name(SensorId(j))] = f.rejected(SensorId(j));
            }
            d["innovations"] = innovations;
            d["rejected"] = rejected;
            return d;
          },
          "The navigation filter's record (navigation = 'filter'): q_estimate, nu_estimate, "
          "estimate_std (16: p, v, theta, b_a, b_g, b_psi), e_estimated, navigation_error (16: "
          "the true error state against the estimate) and nees (its NEES over "
          "nees_degrees_of_freedom states where the filter's time is the row's, else -1) at the "
          "recorded samples; initial_state (17: p, v, quaternion w x y z, b_a, b_g, b_psi); "
          "innovations per aiding "
          "sensor (t, innovation, nis, result: 0 accepted, 1 gate, 2 too old) and the rejected "
          "counts (docs/spec.md §15). Empty arrays without the filter.")
      .def("signals", &signals_dict, py::arg("copy") = true,
           "Recorded signals: dict name -> array (samples x width, 1-D for scalars); copies, or "
           "with copy=False views of the loop's recorder that keep the loop alive (rows already "
           "recorded never change).")
      .def("weights", &weights_dict, py::arg("copy") = true,
           "Recorded weights: dict t, W (samples x entries), V (samples x entries); copies, or "
           "views with copy=False (as signals()).")
      .def(
          "evaluate",
          [](const ClosedLoop& l, double t, const py::object& state, const py::object& tau_prev) {
            const StateVector s = to_eigen<StateVector>(state, "state");
            const Vector6 tp = to_eigen<Vector6>(tau_prev, "tau_prev");
            StageSignals sig;
            StateVector ds = StateVector::Zero();
            const bool ok = l.evaluate(t, s, tp, sig, ds);
            return stage_dict(l, sig, ds, ok);
          },
          py::arg("t"), py::arg("state"), py::arg("tau_prev"),
          "Every intermediate of one evaluation at (t, s) with tau_prev (no noise or current), "
          "as a dict; 'ok' is False on a breach or singular attitude.");

  m.def(
      "simulate_open_loop",
      [](const VehicleParameters& v, const EnvironmentParameters& env, const py::object& q0,
         const py::object& nu0, double duration, double dt, const py::object& tau,
         const py::object& tau_times, const py::object& tau_values) {
        const Vector6 q = to_eigen<Vector6>(q0, "q0"), n = to_eigen<Vector6>(nu0, "nu0");
        Vector6 constant = Vector6::Zero();
        std::vector<double> times;
        std::vector<Vector6> values;
        if (!tau.is_none()) constant = to_eigen<Vector6>(tau, "tau");
        if (!tau_times.is_none() || !tau_values.is_none()) {
          if (tau_times.is_none() || tau_values.is_none())
            throw py::value_error("tau_times and tau_values must be given together");
          times = to_values(tau_times, "tau_times");
          values = to_rows(tau_values, "tau_values");
          if (times.empty()) throw py::value_error("tau_times: must not be empty");
        }
        OpenLoopResult r;
        {
          py::gil_scoped_release release;
          r = simulate_open_loop(v, env, q, n, duration, dt, constant, times, values);
        }
        py::dict d;
        d["t"] = to_numpy(r.t.data(), py::ssize_t(r.t.size()), 1);
        d["q"] = to_numpy(r.q.data(), py::ssize_t(r.t.size()), 6);
        d["nu"] = to_numpy(r.nu.data(), py::ssize_t(r.t.size()), 6);
        d["status"] = r.status;
        return d;
      },
      py::arg("vehicle"), py::arg("environment"), py::arg("q0"), py::arg("nu0"),
      py::arg("duration"), py::arg("dt"), py::arg("tau") = py::none(),
      py::arg("tau_times") = py::none(), py::arg("tau_values") = py::none(),
      "Open-loop RK4 run of the plant under a constant tau or a table (tau_times, tau_values) "
      "interpolated linearly; returns dict t, q, nu, status.");
}

}  // namespace auvfunnel::bindings

"""AddressSanitizer + UndefinedBehaviorSanitizer builds of the C++ core, its tests and the Python
extension, with Eigen's malloc guard armed.

A build with ``-DAUVFUNNEL_SANITIZE=ON -DAUVFUNNEL_MALLOC_GUARD=ON`` (``-fsanitize=address,undefined``
on the core and everything linked to it; the core compiled with ``EIGEN_RUNTIME_NO_MALLOC`` and
without ``NDEBUG``) of the targets ``auvfunnel_tests``, ``auvfunnel_nomalloc_tests`` and ``_core``
is made once per session in a temp dir (``-j2``). It is the project's only C++ test build: the
guard only checks (a program that never forbids allocation runs as before), so the unit tests,
the no-allocation tests of the hot loop and the extension share one core. Then:

* the C++ unit tests run under ASan+UBSan (leak checking on);
* the no-malloc tests run under ASan+UBSan: the hot loop of every mode with Eigen's guard armed,
  and every malloc/calloc/realloc of the core and the test routed through a counting wrapper
  (``ld --wrap``, Linux), which catches what Eigen allocates even where its assertion would not;
* a Python subprocess with the sanitizer runtimes in ``LD_PRELOAD`` (CPython itself is not
  instrumented, so ASan's runtime must come first) imports a temp copy of
  ``python/auvfunnel/*.py`` plus the sanitized ``_core``, runs ``tests/core/test_validation.py`` and a
  workload of short runs of every controller: finished, funnel breach, singular attitude,
  diverged, refused scenarios, the stepping API, parallel threads, a shared loop refused to a
  second thread, and the file round trips. ``ASAN_OPTIONS=detect_leaks=0`` there: CPython
  keeps its interned objects alive at exit by design.

UBSan runs without three of its checks (CMakeLists.txt): ``null`` (ASan reports the
dereference), ``object-size`` (ASan's exact bounds) and ``alignment`` (Eigen's alignment
assertions, armed without NDEBUG); they took the Eigen-heavy units a third longer to compile
(vehicle.cpp: 61 s against 40 s). One unit is compiled with ASan only: ``cpp/src/simulation/batch.cpp`` (the lane backends, every SIMD
target's unrolled loops), where UBSan's checks took the compile from about 140 s to 330 s, the
longest step of this build. The laws and the plant it unrolls are UBSan-checked in the scalar
units (closed_loop.cpp, controller.cpp, vehicle.cpp ...).

Any sanitizer report fails the test (``halt_on_error``; the output is also scanned).
The core is compiled at -O1 (the level ASan recommends) and the bindings at -O0 and under ASan
only (they only convert and forward; UBSan doubled their compile time and -O0 halves it; the
core they call keeps both sanitizers), both with ``-g1`` (line tables: reports
name file and line; full ``-g`` cost a third more compile time), without ``-DNDEBUG`` so that
Eigen's own bounds assertions are armed too.
"""

from __future__ import annotations

import os
import pathlib
import shutil
import subprocess
import sys
import textwrap

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
REPORT_MARKERS = (
    "ERROR: AddressSanitizer",
    "ERROR: LeakSanitizer",
    "runtime error:",
    "SUMMARY: AddressSanitizer",
    "SUMMARY: UndefinedBehaviorSanitizer",
)
BUILD_TIMEOUT = 2400


def _compiler_library(name: str) -> str | None:
    cxx = shutil.which(os.environ.get("CXX", "g++")) or shutil.which("g++")
    if cxx is None:
        return None
    done = subprocess.run([cxx, f"-print-file-name={name}"], capture_output=True, text=True)
    path = done.stdout.strip()
    return path if os.path.isabs(path) and os.path.exists(path) else None


def _reports(text: str) -> list[str]:
    return [line for line in text.splitlines() if any(m in line for m in REPORT_MARKERS)]


@pytest.fixture(scope="session")
def sanitized_build(tmp_path_factory):
    cmake = shutil.which("cmake")
    if cmake is None:
        pytest.fail("cmake is needed for the sanitizer build (pip install '.[test]' brings it)")
    if _compiler_library("libasan.so") is None:
        pytest.fail("the C++ compiler has no libasan (apt-get install g++ brings it)")
    import pybind11

    build = tmp_path_factory.mktemp("sanitize-build")
    configure = [
        cmake,
        "-S",
        str(ROOT),
        "-B",
        str(build),
        "-DAUVFUNNEL_SANITIZE=ON",
        "-DAUVFUNNEL_BUILD_TESTS=ON",
        "-DAUVFUNNEL_MALLOC_GUARD=ON",
        "-DAUVFUNNEL_BUILD_PYTHON=ON",
        "-DCMAKE_BUILD_TYPE=RelWithDebInfo",
        "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -g1",
        f"-Dpybind11_DIR={pybind11.get_cmake_dir()}",
        f"-DPython_EXECUTABLE={sys.executable}",
    ]
    if shutil.which("ninja"):
        configure += ["-G", "Ninja"]
    done = subprocess.run(configure, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stdout[-4000:] + done.stderr[-4000:]
    targets = ["auvfunnel_tests", "auvfunnel_nomalloc_tests", "_core"]
    done = subprocess.run(
        [cmake, "--build", str(build), "-j", "2", "--target", *targets],
        capture_output=True,
        text=True,
        timeout=BUILD_TIMEOUT,
    )
    assert done.returncode == 0, done.stdout[-4000:] + done.stderr[-4000:]
    return build


def _sanitizer_env(**extra) -> dict[str, str]:
    env = dict(os.environ)
    env.update(
        ASAN_OPTIONS="detect_leaks=1:abort_on_error=0:halt_on_error=1:detect_stack_use_after_return=1"
        ":check_initialization_order=1:strict_init_order=1",
        UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1",
    )
    env.update(extra)
    return env


@pytest.mark.parametrize("executable", ["auvfunnel_tests", "auvfunnel_nomalloc_tests"])
def test_cpp_tests_under_asan_and_ubsan(sanitized_build, executable):
    done = subprocess.run(
        [str(sanitized_build / executable)],
        capture_output=True,
        text=True,
        timeout=900,
        env=_sanitizer_env(),
    )
    output = done.stdout + done.stderr
    print(output[-3000:])
    assert not _reports(output), "\n".join(_reports(output)) + "\n" + output[-6000:]
    assert done.returncode == 0, output[-6000:]
    assert " 0 failed" in done.stdout.splitlines()[-1]
    if executable == "auvfunnel_nomalloc_tests":
        # the guards' self-test ran: Eigen's assertion is compiled in (and, on Linux, the
        # malloc counter sees an Eigen temporary)
        assert "ok     guards_catch_an_eigen_temporary" in done.stdout


WORKLOAD = textwrap.dedent(
    '''
    """Short runs of every controller and every way a run can end, under ASan+UBSan."""
    import io, os, sys, tempfile, threading
    import numpy as np
    import auvfunnel as af

    assert "sanitized" in af._core.__file__, af._core.__file__
    CONTROLLERS = ("nfrlc", "ppc_mnn", "nppofc", "pd")
    seen = set()

    def short(number=1, duration=0.3):
        s = af.paper_scenario(number)
        s.duration = duration
        s.record_every = 3
        s.weights.every = 11
        return s

    def run(s, c):
        r = af.simulate(s, c)
        seen.add((c, r.status_name))
        for name in ("t", "q", "e", "tau", "tau_applied", "nu_hat", "W", "V"):
            np.asarray(getattr(r, name)).copy()
        return r

    for c in CONTROLLERS:
        # finished, both scenarios, with noise and current, and a table / sinusoid / constant
        run(short(1), c)
        s = short(2)
        s.environment.measurement_noise_std[:] = 1e-4
        s.environment.current_std[:] = 0.1
        s.environment.seed = 7
        run(s, c)
        s = short(1)
        s.trajectory = af.TableTrajectory([0.0, 0.5, 1.0, 2.0], np.tile([9.0, 9.0, 9.5, 0.7, 0.7, 0.7], (4, 1)))
        run(s, c)
        s = short(1)
        t = af.SinusoidTrajectory(); t.offset = [10, 10, 10, 0.7, 0.7, 0.7]; t.amplitude[:] = 0.2; t.frequency[:] = 1.0
        s.trajectory = t
        run(s, c)
        s = short(1); s.trajectory = af.ConstantTrajectory([9, 9, 9, 0.5, 0.5, 0.5]); s.weights.w_entries = [0, 41]; s.weights.v_entries = [473]
        run(s, c)
        # funnel breach: a fast funnel on yaw
        s = short(1, 3.0); s.gains.funnel.a[5] = 5.0
        run(s, c)
        # singular attitude: a wide pitch funnel and a large initial pitch rate
        s = short(1, 1.0); s.gains.funnel.eta_0[4] = 3.0; s.gains.funnel.eta_inf[4] = 2.9
        s.q0[3] = 0.0; s.q0[5] = 0.0; s.q0[4] = 1.4; s.nu0[4] = 5.0; s.vehicle.tau_max[:] = 1e-3
        run(s, c)
        # diverged: a tiny weight bound, observer peaking bound, a non-finite blow-up
        s = short(1); s.monitors.max_weight_norm = 1e-9
        run(s, c)
        s = short(1); s.monitors.max_observer_rate = 1e-9
        run(s, c)
        s = short(1); s.gains.nfrlc.k_p[:] = 1e308; s.gains.pd.pd_kp[:] = 1e308
        run(s, c)
        s = short(1); s.environment.disturbance_amplitude[:] = 1e308
        run(s, c)
        # refused scenarios
        for mutate in (
            lambda s: setattr(s, "dt", float("nan")),
            lambda s: s.q0.__setitem__(2, 100.0),
            lambda s: s.q0.__setitem__(4, np.pi / 2),
            lambda s: setattr(s.gains.observer, "k_o", 1e-6),
            lambda s: setattr(s.weights, "v_entries", [474]),
        ):
            s = short(1); mutate(s)
            try:
                af.simulate(s, c)
            except ValueError:
                seen.add((c, "refused"))
        # the stepping API, evaluate() and the state
        loop = af.ClosedLoop(short(1, 0.05), c)
        loop.step(); loop.run(7); loop.run(-1); loop.run(3)
        st = loop.state
        d = loop.evaluate(0.01, st, np.zeros(6))
        d = loop.evaluate(0.01, np.full(618, 1e6), np.zeros(6))
        try:
            loop.evaluate(0.0, np.zeros(5), np.zeros(6))
        except ValueError:
            pass
        af.Result.from_loop(loop)

    # sensors and the navigation filter (docs/spec.md §14-15): every sensor, delayed USBL fixes
    # (replays), DVL dropouts and outliers, the ring of checkpoints wrapping, a lost covariance
    for c in CONTROLLERS:
        s = short(1, 3.0); s.control_period = 0.05
        s.sensors = af.SensorSuite.bluerov2(); s.environment.seabed_depth = 30.0
        s.sensors.dvl.dropout_rate = 1.0; s.sensors.dvl.dropout_duration = 0.3
        s.sensors.dvl.outlier_probability = 0.2; s.sensors.dvl.outlier_std = 1.0
        s.sensors.usbl.rate = 2.0; s.sensors.usbl.latency = 0.3
        s.filter.history_duration = 0.5
        s.navigation = "filter"; s.measure_velocity = True
        r = run(s, c)
        r.sensor_samples("dvl"); r.innovations("usbl"); np.asarray(r.nees).copy()
        s.navigation = "truth"
        run(s, c)
        s.navigation = "filter"; s.filter.process_noise_scale = 1e300
        run(s, c)

    # the field's controllers (docs/controllers.md): measured and observed velocity, every
    # period and at 20 Hz, a velocity error that leaves its funnel, copies and pickles
    import copy, pickle
    for name in ("lc_ppc", "funnel", "backstepping"):
        for velocity in (False, True):
            for period in (0.0, 0.05):
                s = short(1, 0.5); s.measure_velocity = velocity; s.control_period = period
                run(s, name)
        law = af.registry.field_law(name).cls()
        copy.deepcopy(law); pickle.loads(pickle.dumps(law))
    p = af.LcPpcParameters(); p.velocity_funnel_initial = np.full(6, 0.6); p.velocity_funnel_final = np.full(6, 0.5)
    assert af.simulate(short(1, 0.5), af.LcPpcController(p)).status.status == af.Status.controller_error
    af.kinematics_derivative_times(np.ones(6) * 0.3, np.ones(6), np.ones(6))

    # parallel loops and a shared loop
    loops = [af.ClosedLoop(short(1 + k % 2, 0.5), CONTROLLERS[k % 4]) for k in range(8)]
    threads = [threading.Thread(target=l.run) for l in loops]
    [t.start() for t in threads]; [t.join() for t in threads]
    s = short(1, 1.0); s.dt = 2.5e-4
    shared = af.ClosedLoop(s, "nfrlc"); errors = []
    def go():
        try:
            shared.run()
        except RuntimeError as e:
            errors.append(e)
    threads = [threading.Thread(target=go) for _ in range(2)]
    [t.start() for t in threads]; [t.join() for t in threads]
    assert shared.status.status == af.Status.finished

    # open loop and helpers
    af.simulate_open_loop(af.VehicleParameters(), af.EnvironmentParameters(), np.zeros(6), np.zeros(6), 0.2, 1e-3, tau=np.ones(6))
    af.simulate_open_loop(af.VehicleParameters(), af.EnvironmentParameters(), np.zeros(6), np.zeros(6), 0.2, 1e-3,
                          tau_times=[0.0, 0.1], tau_values=np.ones((2, 6)))
    for q in (np.zeros(6), np.array([0, 0, 0, 0, np.pi / 2, 0])):
        try:
            af.kinematics_matrix(q)
        except ValueError:
            pass

    # files
    tmp = tempfile.mkdtemp()
    r = af.simulate(short(1), "nfrlc")
    r.save(os.path.join(tmp, "r.npz")); af.load(os.path.join(tmp, "r.npz"))
    short(2).to_toml(os.path.join(tmp, "s.toml")); af.load_scenario(os.path.join(tmp, "s.toml"))
    af.Scenario.from_dict(short(2).to_dict())
    for bad in ({"q0": [1, 2]}, {"vehicle": {"inertia": [[1]]}}, {"trajectory": {"kind": "table", "times": [0, 0], "poses": [[0] * 6] * 2}}):
        try:
            af.Scenario.from_dict(bad)
        except (ValueError, TypeError):
            pass
    print("statuses seen:", sorted({name for _, name in seen}))
    print("WORKLOAD OK", len(seen))
    '''
)


@pytest.fixture(scope="module")
def sanitized_package(sanitized_build, tmp_path_factory):
    """A temp copy of python/auvfunnel/*.py next to the sanitized extension."""
    root = tmp_path_factory.mktemp("sanitized-python")
    package = root / "auvfunnel"
    package.mkdir()
    for source in (ROOT / "python" / "auvfunnel").iterdir():
        if source.suffix in (".py", ".pyi") or source.name == "py.typed":
            shutil.copy2(source, package / source.name)
    (extension,) = sanitized_build.glob("_core*.so")
    # the workload checks that this copy (a name with 'sanitized' in its path) is the one used
    shutil.copy2(extension, package / extension.name)
    return root


def _python_env(package_root: pathlib.Path) -> dict[str, str]:
    preload = [p for p in (_compiler_library("libasan.so"), _compiler_library("libubsan.so")) if p]
    return _sanitizer_env(
        LD_PRELOAD=":".join(preload),
        ASAN_OPTIONS="detect_leaks=0:halt_on_error=1:abort_on_error=0",
        PYTHONPATH=str(package_root),
        PYTHONDONTWRITEBYTECODE="1",
        PYTHONMALLOC="malloc",  # every Python allocation through the intercepted malloc
    )


def _bootstrap(package_root: pathlib.Path, then: str) -> str:
    """Python code that makes the sanitized copy the auvfunnel imported, checks that it is
    (auvfunnel and auvfunnel._core from ``package_root``), says so, then runs ``then``.

    An editable install (scikit-build-core's ``_editable_*`` finder on sys.meta_path) would
    otherwise win over PYTHONPATH and the runs would test the unsanitized build."""
    return (
        textwrap.dedent(
            f"""
        import sys
        sys.meta_path[:] = [
            f for f in sys.meta_path if not type(f).__module__.startswith("_editable")
        ]
        import auvfunnel, auvfunnel._core
        root = {str(package_root)!r}
        for module in (auvfunnel, auvfunnel._core):
            assert module.__file__.startswith(root), ("not the sanitized copy", module.__file__)
        print("SANITIZED CORE", auvfunnel._core.__file__, flush=True)
        """
        )
        + then
    )


def _run_python(args, package_root, timeout, profile=None):
    """Runs ``python <script>`` (args = [script]) or ``python -m pytest ...`` (args = ["-m",
    "pytest", ...]) on the sanitized copy (``profile``: the hypothesis profile, tests/conftest.py)."""
    if args[:2] == ["-m", "pytest"]:
        then = f"import pytest\nsys.exit(pytest.main({args[2:]!r}))\n"
    else:
        (script,) = args
        then = f"import runpy\nrunpy.run_path({script!r}, run_name='__main__')\n"
    done = subprocess.run(
        [sys.executable, "-c", _bootstrap(package_root, then)],
        capture_output=True,
        text=True,
        timeout=timeout,
        env=dict(_python_env(package_root), **({"HYPOTHESIS_PROFILE": profile} if profile else {})),
        cwd=str(ROOT),
    )
    output = done.stdout + done.stderr
    print(output[-3000:])
    reports = _reports(output)
    assert not reports, "\n".join(reports) + "\n" + output[-8000:]
    assert done.returncode == 0, output[-8000:]
    (extension,) = package_root.glob("auvfunnel/_core*.so")
    assert f"SANITIZED CORE {extension}" in output, output[-3000:]
    return output


def test_python_workload_under_asan_and_ubsan(sanitized_package, tmp_path):
    script = tmp_path / "workload.py"
    script.write_text(WORKLOAD)
    output = _run_python([str(script)], sanitized_package, timeout=900)
    assert "WORKLOAD OK" in output
    statuses = ("finished", "funnel_breach", "singular_attitude", "diverged", "refused")
    for status in (*statuses, "navigation_failed"):
        assert status in output.split("statuses seen:")[1].splitlines()[0], status


def test_validation_tests_under_asan_and_ubsan(sanitized_package):
    output = _run_python(
        ["-m", "pytest", "-q", "-p", "no:cacheprovider", "tests/core/test_validation.py"],
        sanitized_package,
        timeout=900,
    )
    assert " passed" in output and " failed" not in output


def test_property_and_concurrency_tests_under_asan_and_ubsan(sanitized_package):
    """The hypothesis properties (the 'sanitize' profile: 10 draws each, the 'ci' profile's 60
    already ran on the Release core) and the thread/file tests on the sanitized core. Left out:
    the memory-limit probe (ASan reserves terabytes of address space, which the probe's
    RLIMIT_AS forbids) and the every-byte truncation of a scenario file (a Python parser's work,
    in the full suite on the Release core; the mid-line truncations stay)."""
    output = _run_python(
        [
            "-m",
            "pytest",
            "-q",
            "-p",
            "no:cacheprovider",
            "tests/core/test_properties.py",
            "tests/core/test_concurrency.py",
            "-k",
            "not huge_valid_duration and not test_truncated_scenario_files_are_refused",
            "-W",
            "ignore::DeprecationWarning",
        ],
        sanitized_package,
        timeout=1800,
        profile="sanitize",
    )
    assert " passed" in output and " failed" not in output

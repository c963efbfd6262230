"""The installed C++ package: a user's own CMake project (examples/cpp) finds it with
find_package(auvfunnel CONFIG), builds a ~30-line controller against it and runs Scenario 1;
its numbers equal those of the same controller written in Python. The same project's plugin
library (auvfunnel/plugin.hpp) runs as a PluginController and on the benchmark, without bindings."""

from __future__ import annotations

import os
import pickle
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import auvfunnel as af

ROOT = Path(__file__).resolve().parents[2]


class FiniteDifferencePD(af.Controller):
    def reset(self, scenario):
        self.previous = None

    def update(self, t, m):
        e = m.q - m.q_desired
        rate = np.zeros(6) if self.previous is None else (e - self.previous) / m.period
        self.previous = e
        return af.kinematics_matrix(m.q).T @ (-100.0 * e - 300.0 * rate)


@pytest.fixture(scope="module")
def example_build(tmp_path_factory):
    """examples/cpp configured and built against the installed package (both targets)."""
    if shutil.which("cmake") is None:
        pytest.fail("cmake is needed (pip install '.[test]')")
    package = Path(af.cmake_dir())  # FileNotFoundError when the package was not installed
    assert (package / "auvfunnelConfig.cmake").is_file()
    assert (Path(af.get_include()) / "auvfunnel" / "closed_loop.hpp").is_file()
    build = tmp_path_factory.mktemp("example") / "build"
    configure = [
        "cmake",
        "-S",
        str(ROOT / "examples" / "cpp"),
        "-B",
        str(build),
        f"-Dauvfunnel_DIR={package}",
        "-DCMAKE_BUILD_TYPE=Release",
    ]
    if _eigen_prefixes():
        configure.append("-DCMAKE_PREFIX_PATH=" + ";".join(_eigen_prefixes()))
    if shutil.which("ninja"):
        configure += ["-G", "Ninja"]
    env = dict(os.environ)
    for step in (configure, ["cmake", "--build", str(build)]):
        done = subprocess.run(step, capture_output=True, text=True, env=env)
        assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    return build


def _eigen_prefixes():
    return [str(Path(p) / "cmeel.prefix") for p in sys.path if (Path(p) / "cmeel.prefix").is_dir()]


def test_cpp_example_builds_and_runs_against_the_installed_package(example_build):
    build = example_build
    ran = subprocess.run(
        [str(build / "my_controller")], capture_output=True, text=True, timeout=120
    )
    assert ran.returncode == 0, ran.stdout + ran.stderr
    assert "controller cpp_pd: finished at t = 100 s" in ran.stdout
    margins = [float(v) for v in re.search(r"min_margin (.*)", ran.stdout).group(1).split()]

    scenario = af.paper_scenario(1)
    scenario.control_period = 0.01
    python = af.simulate(scenario, FiniteDifferencePD())
    np.testing.assert_allclose(margins, python.min_margin, rtol=1e-3, atol=1e-3)


def _plugin(build):
    return str(build / "libmy_controller_plugin.so")


def test_the_plugin_runs_the_cpp_controller_without_bindings(example_build):
    """The plugin's controller is the executable's (same margins as it prints), made with the
    options given, a fresh one per copy or pickle, and runs bit for bit like a second one."""
    ran = subprocess.run(
        [str(example_build / "my_controller")], capture_output=True, text=True, timeout=120
    )
    printed = [float(v) for v in re.search(r"min_margin (.*)", ran.stdout).group(1).split()]
    scenario = af.paper_scenario(1)
    scenario.control_period = 0.01
    controller = af.PluginController(_plugin(example_build), "100 300")
    assert controller.name() == "cpp_pd"
    first = af.simulate(scenario, controller)
    assert first.status.status == af.Status.finished
    np.testing.assert_allclose(first.min_margin, printed, rtol=5e-4, atol=1e-4)  # 4 digits
    again = af.simulate(scenario, pickle.loads(pickle.dumps(controller)))
    np.testing.assert_array_equal(again.q, first.q)
    # other options, another controller
    softer = af.simulate(scenario, af.PluginController(_plugin(example_build), "50 300"))
    assert not np.array_equal(softer.q, first.q)
    python = af.simulate(scenario, FiniteDifferencePD())
    np.testing.assert_allclose(first.q, python.q, rtol=1e-9, atol=1e-9)


def test_the_plugin_on_the_benchmark_threads_and_processes(example_build, tmp_path):
    """`auvfunnel bench quick --controller lib.so:options`: the same file from threads and
    processes (the workers load the library from its absolute path)."""
    from auvfunnel.cli import main

    spec = _plugin(example_build) + ":100 300"
    for backend in ("threads", "processes"):
        code = main(
            ["bench", "quick-v1", "--controller", spec, "--out", str(tmp_path / backend)]
            + ["--backend", backend, "--workers", "2"]
        )
        assert code == 0
    threads = (tmp_path / "threads" / "results.json").read_bytes()
    assert threads == (tmp_path / "processes" / "results.json").read_bytes()
    assert b'"cpp_pd"' in threads


def test_a_plugin_that_cannot_run_is_refused_before_any_case(example_build, tmp_path):
    with pytest.raises(ValueError, match=r"could not make its controller: options: expected"):
        af.PluginController(_plugin(example_build), "1 2 3")
    with pytest.raises(ValueError, match="no plugin library"):
        af.bench.run("quick-v1", str(tmp_path / "missing.so"))
    with pytest.raises(ValueError, match="is not an auvfunnel controller plugin"):
        af.PluginController("libm.so.6")  # a shared library, not a plugin
    # the layout check: a library built against other headers is refused by name
    source = tmp_path / "other_headers.cpp"
    source.write_text(
        "#include <cstdint>\n"
        "struct Abi { std::uint32_t field[7]; };\n"
        'extern "C" void auvfunnel_plugin_abi(Abi* a) {\n'
        "  for (auto& f : a->field) f = 0;\n"
        "  a->field[0] = 99;\n"
        "}\n"
        'extern "C" void* auvfunnel_plugin_create(const char*) { return nullptr; }\n'
        'extern "C" void auvfunnel_plugin_destroy(void*) {}\n'
        'extern "C" const char* auvfunnel_plugin_error() { return ""; }\n'
    )
    library = tmp_path / "libother.so"
    compiler = shutil.which("c++") or shutil.which("g++")
    done = subprocess.run(
        [compiler, "-shared", "-fPIC", str(source), "-o", str(library)],
        capture_output=True,
        text=True,
    )
    assert done.returncode == 0, done.stderr
    with pytest.raises(ValueError, match=r"interface_version 99 in the plugin, 1 here"):
        af.PluginController(str(library))


def test_a_plugin_controller_that_throws_ends_its_run_with_controller_error(tmp_path):
    """A C++ exception from the plugin's update() is the run's controller_error, with its
    message; the samples before it are kept."""
    source = tmp_path / "throwing.cpp"
    source.write_text(
        "#include <auvfunnel/plugin.hpp>\n"
        "#include <stdexcept>\n"
        "class Throwing : public auvfunnel::Controller {\n"
        " public:\n"
        "  void reset(const auvfunnel::Scenario&) override {}\n"
        "  auvfunnel::Vector6 update(double t, const auvfunnel::Measurement&) override {\n"
        '    if (t > 0.5) throw std::runtime_error("the plugin gave up");\n'
        "    return auvfunnel::Vector6::Zero();\n"
        "  }\n"
        "};\n"
        "AUVFUNNEL_CONTROLLER_PLUGIN(Throwing)\n"
    )
    library = tmp_path / "libthrowing.so"
    include = [f"-I{af.get_include()}"] + [
        f"-I{Path(p) / 'include' / 'eigen3'}" for p in _eigen_prefixes()
    ]
    compiler = shutil.which("c++") or shutil.which("g++")
    done = subprocess.run(
        [compiler, "-std=c++17", "-O1", "-shared", "-fPIC", *include, str(source)]
        + ["-o", str(library)],
        capture_output=True,
        text=True,
    )
    assert done.returncode == 0, done.stderr[-3000:]
    scenario = af.paper_scenario(1)
    scenario.duration = 2.0
    scenario.control_period = 0.1
    result = af.simulate(scenario, af.PluginController(str(library)))
    assert result.status.status == af.Status.controller_error
    assert "the plugin gave up" in result.status.message
    assert 0.5 < result.status.time < 0.7
    assert result.t[-1] > 0.5

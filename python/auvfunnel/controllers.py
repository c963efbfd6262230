"""Controllers: the base class for your own, the built-in laws, and how runs accept them.

A controller is an object with its own states behind one interface (the C++
``auvfunnel::Controller``): ``reset(scenario)`` once before a run, then
``update(t, measurement) -> tau`` once per control period, tau (6 generalized forces in the body
frame, N and N m, before the saturation (3)) held in between. Subclass :class:`Controller`::

    class MyPD(af.Controller):
        def __init__(self, kp=100.0, kd=300.0):
            super().__init__()
            self.kp, self.kd = kp, kd

        def reset(self, scenario):
            self.previous = None

        def update(self, t, m):
            e = m.q - m.q_desired
            rate = 0.0 if self.previous is None else (e - self.previous) / m.period
            self.previous = e
            return -self.kp * e - self.kd * rate

    result = af.simulate(scenario, controller=MyPD())

A controller written in C++ only (against the installed headers, ``auvfunnel/plugin.hpp``) runs
as a :class:`PluginController` loaded from its shared library, without bindings of its own.

The built-in laws (listed once in :mod:`auvfunnel.registry`) are :class:`NfrlcController`,
:class:`PpcMnnController`, :class:`NppofcController` and :class:`PdController` (or their names,
``"nfrlc"`` ...). Wherever
a run takes a controller (:func:`~auvfunnel.simulate`, :func:`~auvfunnel.compare`,
:func:`~auvfunnel.sweep`) it takes a name, a :class:`ControllerKind`, a controller object (each
run gets its own deep copy where several run) or a factory (a class or any callable returning a
controller, called once per run).
"""

from __future__ import annotations

import copy
import os
import pickle
import re
from typing import Any, Callable, Union

from . import _core, registry

__all__ = [
    "Controller",
    "ControllerLike",
    "controller_label",
    "fresh_controller",
    "check_picklable",
    "plugin_from_spec",
]

# a C++ plugin library (auvfunnel/plugin.hpp), optionally with its options: lib.so[:options]
_PLUGIN = re.compile(r"^(.+\.(?:so|dylib|dll)(?:\.[0-9]+)*)(?::(.*))?$", re.DOTALL)


def plugin_from_spec(text: str) -> _core.PluginController | None:
    """The C++ plugin controller of ``lib.so`` or ``lib.so:options`` (the options handed to its
    constructor as they are), with the library's absolute path (so that workers load the same
    file); None when ``text`` does not name a shared library. ValueError when the file is
    missing or is not a plugin this installation can run."""
    match = _PLUGIN.match(text)
    if match is None:
        return None
    library, options = match.group(1), match.group(2) or ""
    if not os.path.isfile(library):
        raise ValueError(f"controller: no plugin library {library!r}")
    try:
        return _core.PluginController(os.path.abspath(library), options)
    except ValueError as error:
        raise ValueError(f"controller: {error}") from None


def _rebuild(cls: type, state: dict[str, Any]) -> Controller:
    obj = cls.__new__(cls)
    _core.Controller.__init__(obj)
    obj.__dict__.update(state)
    return obj


def _check_name(name: str) -> None:
    """ValueError listing every name a run takes, for a name that is none of them."""
    if name not in registry.ALL_NAMES:
        raise ValueError(
            f"controller: expected one of {', '.join(registry.ALL_NAMES)} (or a Controller), "
            f"got {name!r}"
        )


def _builtin(name: str) -> _core.BuiltinController:
    return _core.make_controller(_core.controller_from_name(name))


class Controller(_core.Controller):
    """Base class of a user controller (see the module's docstring for an example).

    Implement ``update(self, t, measurement)`` returning tau (6 floats, N and N m) and, where the
    controller has states, ``reset(self, scenario)`` (here a no-op). ``measurement`` is an
    :class:`auvfunnel.Measurement`: ``t``, ``period``, ``q`` (the measured pose, delayed and
    noisy as the scenario says), ``q_desired``, ``q_desired_dot``, ``q_desired_ddot``,
    ``eta_lower``, ``eta_upper``, ``tau_applied_previous`` and ``nu`` (None unless
    ``Scenario.measure_velocity``). Return True from ``enforces_funnel()`` to end runs at a funnel
    breach; by default a breach is reported in the metrics and the run goes on. An exception, a
    non-finite tau or a wrong shape ends the run with status ``controller_error`` (the message
    names the time and the cause), keeping every sample recorded before.

    Controllers pickle with their ``__dict__`` (for the ``processes`` and ``dask`` sweep
    backends: the class must then be importable by the workers).
    """

    def __init__(self) -> None:
        super().__init__()

    def reset(self, scenario: _core.Scenario) -> None:
        """Called once before each run with its scenario (default: nothing to reset)."""

    def __reduce_ex__(self, protocol: Any) -> tuple:
        return (_rebuild, (type(self), dict(self.__dict__)))


ControllerLike = Union[str, _core.ControllerKind, _core.Controller, Callable[[], _core.Controller]]
"""What a run takes as its controller: a built-in name, a ControllerKind, a controller object or a
factory of one."""


def _is_factory(controller: Any) -> bool:
    return callable(controller) and not isinstance(
        controller, (str, _core.ControllerKind, _core.Controller)
    )


def fresh_controller(controller: ControllerLike) -> str | _core.Controller:
    """What one run should use: a name stays a name; a controller object is deep-copied (so that
    runs never share states); a factory is called."""
    if isinstance(controller, _core.ControllerKind):
        return _core.controller_name(controller)
    if isinstance(controller, str):
        if controller in registry.FIELD_NAMES:
            return registry.field_law(controller).cls()  # a fresh law with its default gains
        _check_name(controller)
        return controller
    if isinstance(controller, _core.Controller):
        return copy.deepcopy(controller)
    if _is_factory(controller):
        made = controller()
        if not isinstance(made, _core.Controller):
            raise TypeError(
                f"controller: the factory {controller!r} returned {type(made).__name__}, expected "
                "an auvfunnel.Controller"
            )
        return made
    names = ", ".join(repr(name) for name in registry.ALL_NAMES)
    raise TypeError(
        f"controller: expected a name ({names}), a ControllerKind, an auvfunnel.Controller or a "
        f"factory of one, got {type(controller).__name__}"
    )


def controller_label(controller: ControllerLike) -> str:
    """The name a run of ``controller`` is reported under (its ``name()``)."""
    made = fresh_controller(controller) if _is_factory(controller) else controller
    if isinstance(made, _core.ControllerKind):
        return _core.controller_name(made)
    if isinstance(made, str):
        if made not in registry.FIELD_NAMES and registry.tuned_base(made) is None:
            _check_name(made)
        return made
    if isinstance(made, _core.Controller):
        return made.name()
    raise TypeError(f"controller: cannot name {type(controller).__name__}")


def check_picklable(controller: ControllerLike, backend: str) -> None:
    """Raise a clear TypeError, before any case runs, when ``controller`` cannot travel to the
    workers of ``backend``."""
    if isinstance(controller, (str, _core.ControllerKind)):
        return
    try:
        pickle.loads(pickle.dumps(controller))
    except Exception as error:  # noqa: BLE001 - pickling fails in many ways
        raise TypeError(
            f"controller {controller!r} cannot be pickled for the {backend!r} backend "
            f"({type(error).__name__}: {error}); define its class at module level of a module "
            "the workers can import, keep its attributes picklable, or use backend='threads'"
        ) from None

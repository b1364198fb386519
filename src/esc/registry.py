"""Small name -> implementation registries for the extension points.

Each extension point keeps one :class:`Registry`: prior backends
(:data:`esc.reasoning.backend.PRIORS`), detectors (:data:`esc.perception.detection.DETECTORS`)
and PSL solvers (:data:`esc.planner.psl.SOLVERS`). An implementation registers itself with one
decorator line, as habitat-lab's measures do (``@registry.register_measure``)::

    @PRIORS.register("fixed", help="0.3 everywhere")
    class FixedBackend: ...

A registration may also name the implementation's own **settings**, a config dataclass
declared with :func:`esc.config.param` (``@DETECTORS.register("sim", config=SimSettings)``).
Its fields become the node's parameters under the implementation's name
(``sim.noise``, as a Nav2 plugin's parameters sit under the plugin's name), documented in
docs/parameters.md, and the factory receives the filled object (:meth:`Registry.settings`).

Everything that lists the names reads them from the registry: the config field's ``choices``
(so ``ros2 param describe``, ``esc info --params`` and docs/parameters.md), the ``esc`` command
line's ``choices`` and the code that builds the implementation the configuration names. A
registry is also a live, read-only collection of its names (``in``, iteration, ``len``), so it
can be given wherever a tuple of names was.

Built-in implementations live in the modules named by ``modules``; they are imported the first
time the registry is asked for a name, so importing a registry is cheap and the names are
complete whenever they are read. Built-in names come first, in the order of ``modules`` and then
of registration; names registered from elsewhere (a plugin, a test) follow in registration
order. docs/extending.md walks through adding one of each kind.

Example
-------
>>> shapes: Registry[type] = Registry("shape")
>>> @shapes.register("square", help="four equal sides")
... class Square:
...     sides = 4
>>> shapes.get("square").sides
4
>>> "square" in shapes, shapes.names(), shapes.help("square")
(True, ('square',), 'four equal sides')
>>> try:
...     shapes.get("circle")
... except KeyError as exc:  # UnknownNameError
...     print(exc)
unknown shape 'circle' (known: square)
"""

from __future__ import annotations

import dataclasses
import importlib
import re
import threading
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Generic, TypeVar, cast

__all__ = ["Entry", "LazyNames", "Registry", "UnknownNameError"]

T = TypeVar("T")
S = TypeVar("S")

# Names travel in ROS parameters, YAML, ``--prior BACKEND[:MODEL]`` and comma-separated lists.
_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]*")
# A name with settings is also the prefix of their ROS parameters (``sim.noise``): one token.
_PREFIX = re.compile(r"[A-Za-z][A-Za-z0-9_]*")


class UnknownNameError(KeyError):
    """A name no implementation is registered under; the message lists the known ones."""

    def __init__(self, kind: str, name: str, known: Sequence[str]) -> None:
        super().__init__(name)
        self.kind, self.name, self.known = kind, name, tuple(known)
        self.message = (f"unknown {kind} {name!r} (known: {', '.join(self.known) or 'none'})")

    def __str__(self) -> str:  # KeyError would show the repr of its argument
        return self.message


@dataclass(frozen=True)
class Entry(Generic[T]):
    """One registration: the name, the implementation, a one-line help, the module that
    defines it (empty for a value that is not a class or function) and its settings class
    (None when it has none)."""

    name: str
    value: T
    help: str
    module: str
    config: type | None = None

    @property
    def prefix(self) -> str:
        """Where its settings sit among the node's parameters: ``"sim."``."""
        return f"{self.name}."


def _origin(value: object) -> tuple[str, str] | None:
    """(module, qualified name) of a class or function; None for other objects."""
    module = getattr(value, "__module__", None)
    qualname = getattr(value, "__qualname__", None)
    if isinstance(module, str) and isinstance(qualname, str):
        return module, qualname
    return None


def _label(value: object) -> str:
    origin = _origin(value)
    return ".".join(origin) if origin else repr(value)


class Registry(Generic[T]):
    """Implementations of one extension point, by name.

    :param kind: what is registered, for messages (``"prior backend"``).
    :param modules: modules holding the built-in implementations, imported on first lookup.
    :param requires: attributes every registered value must have (checked at registration,
        e.g. ``("from_config",)``), so a wrong registration fails at import with its name.
    """

    def __init__(self, kind: str, *, modules: Sequence[str] = (),
                 requires: Sequence[str] = ()) -> None:
        self.kind = kind
        self.modules = tuple(modules)
        self.requires = tuple(requires)
        self._entries: dict[str, Entry[T]] = {}
        self._lock = threading.RLock()
        self._loaded = False
        self._loading = False

    # -- registering -------------------------------------------------------------------------
    def register(self, name: str, *, help: str = "",  # noqa: A002
                 config: type | None = None) -> Callable[[S], S]:
        """Decorator: record the decorated class or function under ``name``.

        The decorated object is returned unchanged. It must fit the registry's interface
        ``T`` (the registry does not re-check its signature; ``requires`` is checked).

        :param config: the implementation's own settings: a frozen dataclass whose fields are
            declared with :func:`esc.config.param` (a default, a description, a range); they
            become parameters named ``<name>.<field>``.
        :raises ValueError: ``name`` is taken by another implementation, or is not a plain
            name (letters, digits, ``_ . -``; no spaces, commas or colons; with ``config``,
            letters, digits and ``_`` only, as it prefixes parameter names).
        :raises TypeError: the object lacks an attribute in ``requires``, or ``config`` is not
            such a dataclass.
        """

        def decorate(obj: S) -> S:
            self.add(name, cast(T, obj), help=help, config=config)
            return obj

        return decorate

    def add(self, name: str, value: T, *, help: str = "",  # noqa: A002
            config: type | None = None) -> T:
        """Record ``value`` under ``name`` (the non-decorator form of :meth:`register`)."""
        if not isinstance(name, str) or not _NAME.fullmatch(name):
            raise ValueError(f"{self.kind} name {name!r} must be letters, digits and _ . - "
                             "(starting with a letter or digit)")
        missing = [a for a in self.requires if not hasattr(value, a)]
        if missing:
            raise TypeError(f"{self.kind} {name!r}: {_label(value)} has no "
                            f"{', '.join(missing)}")
        if config is not None:
            _check_config(self.kind, name, config)
        origin = _origin(value)
        with self._lock:
            old = self._entries.get(name)
            # The same class or function again (its module imported twice) replaces itself.
            if old is not None and old.value is not value and (
                    origin is None or _origin(old.value) != origin):
                raise ValueError(f"{self.kind} {name!r} is already registered by "
                                 f"{_label(old.value)}")
            self._entries[name] = Entry(name, value, " ".join(help.split()),
                                        origin[0] if origin else "", config)
        return value

    def unregister(self, name: str) -> None:
        """Remove ``name`` (a test's own registration, for instance).

        :raises UnknownNameError: nothing is registered under ``name``.
        """
        with self._lock:
            if name not in self._entries:
                raise UnknownNameError(self.kind, name, self.names())
            del self._entries[name]

    # -- looking up --------------------------------------------------------------------------
    def _load(self) -> None:
        if self._loaded:
            return
        with self._lock:
            if self._loaded or self._loading:  # a built-in module asking while it imports
                return
            self._loading = True
            try:
                for module in self.modules:
                    importlib.import_module(module)
            finally:
                self._loading = False
            self._loaded = True

    def entry(self, name: str) -> Entry[T]:
        """The registration behind ``name``; raises :class:`UnknownNameError`."""
        self._load()
        found = self._entries.get(name)
        if found is None:
            raise UnknownNameError(self.kind, name, self.names())
        return found

    def get(self, name: str) -> T:
        """The implementation registered under ``name``; raises :class:`UnknownNameError`
        (a ``KeyError``) whose message lists the known names."""
        return self.entry(name).value

    def help(self, name: str) -> str:
        """The one-line help given at registration (may be empty)."""
        return self.entry(name).help

    def config(self, name: str) -> type | None:
        """The settings class registered with ``name`` (None when it has none)."""
        return self.entry(name).config

    def settings(self, name: str, given: Mapping[str, Any] | None = None) -> Any:
        """The settings ``name``'s factory receives: ``given[name]`` when there, else its
        config's defaults; None for an implementation registered without ``config``.

        :raises UnknownNameError: nothing is registered under ``name``.
        :raises TypeError: ``given[name]`` is not an instance of the registered config.
        """
        cls = self.config(name)
        if cls is None:
            return None
        found = (given or {}).get(name)
        if found is None:
            return cls()
        if not isinstance(found, cls):
            raise TypeError(f"{self.kind} {name!r}: settings {found!r} are not a "
                            f"{cls.__name__}")
        return found

    def configured(self) -> tuple[Entry[T], ...]:
        """The registrations that have settings, in the order of :meth:`names`."""
        return tuple(e for e in (self.entry(n) for n in self.names()) if e.config is not None)

    def names(self) -> tuple[str, ...]:
        """Every registered name: those defined in ``modules``, in that order, then the others,
        each group in registration order."""
        self._load()
        rank = {m: i for i, m in enumerate(self.modules)}
        with self._lock:
            entries = list(self._entries.values())
        order = sorted(range(len(entries)),
                       key=lambda i: (rank.get(entries[i].module, len(rank)), i))
        return tuple(entries[i].name for i in order)

    def describe(self) -> str:
        """``"a (help of a), b"``: every name with its help, for parameter descriptions."""
        return ", ".join(f"{n} ({h})" if (h := self.help(n)) else n for n in self.names())

    # -- a live collection of the names ------------------------------------------------------
    def __contains__(self, name: object) -> bool:
        if not isinstance(name, str):
            return False
        self._load()
        return name in self._entries

    def __iter__(self) -> Iterator[str]:
        return iter(self.names())

    def __len__(self) -> int:
        return len(self.names())

    def __repr__(self) -> str:
        return f"Registry({self.kind!r}: {', '.join(self.names())})"


def _check_config(kind: str, name: str, config: type) -> None:
    """Refuse a settings class that cannot become parameters under ``name``."""
    if not _PREFIX.fullmatch(name):
        raise ValueError(f"{kind} {name!r} has settings, so its name prefixes parameter names: "
                         "it must be letters, digits and _ (starting with a letter)")
    if not isinstance(config, type) or not dataclasses.is_dataclass(config):
        raise TypeError(f"{kind} {name!r}: config {config!r} is not a dataclass")
    bare = [f.name for f in dataclasses.fields(config)
            if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING]
    if bare:
        raise TypeError(f"{kind} {name!r}: {config.__name__} field(s) {', '.join(bare)} have "
                        "no default (declare each with esc.config.param)")


class LazyNames:
    """The names of a registry that is imported only when they are first read.

    For ``argparse`` ``choices`` (give the argument a ``metavar`` too: argparse then reads the
    names only to check a value or to print help), so ``esc --help`` imports no backend.

    :param target: ``"module:ATTRIBUTE"`` of a :class:`Registry`.

    >>> names = LazyNames("esc.planner.psl:SOLVERS")
    >>> "onehot" in names, "bruteforce" in names
    (True, False)
    """

    def __init__(self, target: str) -> None:
        self.target = target
        self._registry: Registry[Any] | None = None

    def registry(self) -> Registry[Any]:
        """The registry itself (imported on first use)."""
        if self._registry is None:
            module, _, attr = self.target.partition(":")
            found = getattr(importlib.import_module(module), attr)
            if not isinstance(found, Registry):
                raise TypeError(f"{self.target} is not a Registry")
            self._registry = found
        return self._registry

    def names(self) -> tuple[str, ...]:
        """The registry's names (see :meth:`Registry.names`)."""
        return self.registry().names()

    def __contains__(self, name: object) -> bool:
        return name in self.registry()

    def __iter__(self) -> Iterator[str]:
        return iter(self.registry())

    def __len__(self) -> int:
        return len(self.registry())

    def __repr__(self) -> str:
        return f"LazyNames({self.target!r})"

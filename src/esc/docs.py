"""Reference tables generated from the code (``esc info --params``, ``esc info --topics``)."""

from __future__ import annotations

from esc.config import fields_of, settings_field
from esc.lifecycle_plan import ManagerConfig
from esc.mapping.config import MappingConfig
from esc.perception.config import PerceptionConfig
from esc.planner.config import PlannerConfig
from esc.reasoning.config import ReasoningConfig
from esc.sim.config import SimConfig

# The config dataclass behind each node's ROS parameters.
NODE_CONFIGS: dict[str, type] = {
    "sim_bridge_node": SimConfig,
    "perception_node": PerceptionConfig,
    "mapping_node": MappingConfig,
    "reasoning_node": ReasoningConfig,
    "planner_node": PlannerConfig,
    "lifecycle_manager": ManagerConfig,
}


# Parameters every node of the graph declares besides its config's (rclpy's clock; the
# lifecycle mixin's autostart, esc.ros.lifecycle).
COMMON_PARAMETERS = frozenset({"use_sim_time", "autostart"})


def node_parameters(node: str) -> frozenset[str] | None:
    """Every parameter name ``node`` can declare: its config's fields, each configured
    backend's (``<backend>.<field>``) and :data:`COMMON_PARAMETERS`; None for a node this
    table does not know."""
    cls = NODE_CONFIGS.get(node)
    if cls is None:
        return None
    names = {name for name, *_ in fields_of(cls)} | COMMON_PARAMETERS
    found = settings_field(cls)
    if found is not None:
        for entry in found[1].configured():
            assert entry.config is not None
            names |= {entry.prefix + name for name, *_ in fields_of(entry.config)}
    return frozenset(names)


def _fmt(value: object) -> str:
    if isinstance(value, tuple):
        text = ", ".join(map(str, value))
        return f"`[{text[:60]}{'…' if len(text) > 60 else ''}]`"
    return f"`{value}`"


def _num(x: float) -> str:
    return str(int(x)) if float(x).is_integer() else f"{x:g}"


def _rows(cls: type, prefix: str = "") -> list[str]:
    out = ["| parameter | type | default | range | description |", "|---|---|---|---|---|"]
    for name, default, meta, _ in fields_of(cls):
        kind = ("string[]" if isinstance(default, tuple) else type(default).__name__)
        if meta.choices:
            rng = " \\| ".join(meta.choices)
        elif meta.min is not None or meta.max is not None:
            lo = "" if meta.min is None else _num(meta.min)
            hi = "" if meta.max is None else _num(meta.max)
            rng = f"{lo} … {hi}"
        else:
            rng = ""
        desc = meta.description + (f" [{meta.unit}]" if meta.unit else "")
        if meta.registry() is not None:  # an extension point: say what each one is
            desc += f" One of: {meta.choices_text()}."
        out.append(f"| `{prefix}{name}` | {kind} | {_fmt(default)} | {rng} | {desc} |")
    return out


def parameters_markdown() -> str:
    """One table per node (name, type, default, range or choices, description), then one per
    backend with settings of its own (its parameters ``<backend>.<field>``)."""
    out: list[str] = []
    for node, cls in NODE_CONFIGS.items():
        out += [f"## {node}", "", f"Config: `{cls.__module__}.{cls.__name__}`.", "",
                *_rows(cls), ""]
        found = settings_field(cls)
        if found is None:
            continue
        registry = found[1]
        for entry in registry.configured():
            assert entry.config is not None
            out += [f"### {node}: `{entry.name}` {registry.kind}", "",
                    f"Declared when a parameter choosing the {registry.kind} names "
                    f"`{entry.name}`. Config: "
                    f"`{entry.config.__module__}.{entry.config.__name__}`.", "",
                    *_rows(entry.config, entry.prefix), ""]
    return "\n".join(out)

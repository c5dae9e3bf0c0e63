"""``smabundle params [--json]``: the resolved parameters with units, and derived quantities."""

from __future__ import annotations

import json

from .. import cli


def _unit(name: str) -> str:
    """The unit spelled by a field name's suffix, for the human table."""
    suffixes = (
        ("_ohm_m", "ohm m"), ("_kg_per_m3", "kg/m^3"), ("_J_per_kgK", "J/(kg K)"),
        ("_W_per_m2K", "W/(m^2 K)"), ("_Pa_per_K", "Pa/K"), ("_N_s_per_m", "N s/m"),
        ("_m_per_s2", "m/s^2"), ("_J_per_K", "J/K"), ("_m2", "m^2"), ("_m3", "m^3"),
        ("_ohm", "ohm"), ("_Pa", "Pa"), ("_kg", "kg"), ("_mm", "mm"), ("_Hz", "Hz"),
        ("_C", "C"), ("_K", "K"), ("_V", "V"), ("_A", "A"), ("_N", "N"), ("_s", "s"),
        ("_m", "m"),
    )
    for suffix, unit in suffixes:
        if name.endswith(suffix):
            return unit
    return ""


def _fmt(value) -> str:
    if isinstance(value, float):
        return f"{value:.6g}"
    return str(value)


def format_table(config) -> str:
    """The configuration and its derived quantities as an aligned text table."""
    lines = []
    rows = []
    for section, values in config.to_dict().items():
        for name, value in values.items():
            rows.append((f"{section}.{name}", _fmt(value), _unit(name)))
    for name, value in config.derived().items():
        rows.append((f"derived.{name}", _fmt(value), _unit(name)))
    width = max(len(r[0]) for r in rows)
    vwidth = max(len(r[1]) for r in rows)
    current = None
    for key, value, unit in rows:
        section = key.split(".", 1)[0]
        if section != current:
            if current is not None:
                lines.append("")
            lines.append(f"[{section}]")
            current = section
        lines.append(f"  {key:<{width}}  {value:>{vwidth}}  {unit}".rstrip())
    return "\n".join(lines)


def run(args) -> int:
    config = cli.config_from_args(args)
    if args.json:
        payload = dict(config.to_dict())
        payload["derived"] = config.derived()
        print(json.dumps(payload, indent=2))
    else:
        print(format_table(config))
    return 0


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "params", help="show the resolved parameters with units and derived quantities",
        description="The resolved configuration (the paper's, then --config, then --set), "
        "with units, and the derived quantities.",
    )
    cli.add_config_arguments(p)
    p.add_argument("--json", action="store_true", help="print JSON (sections and 'derived')")
    p.set_defaults(func=run)

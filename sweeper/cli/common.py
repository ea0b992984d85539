"""Helpers shared by the sub-commands."""


def parse_overrides(items):
    """['name=value', ...] -> {name: float}; ValueError naming the bad item."""
    overrides = {}
    for item in items:
        name, sep, value = item.partition("=")
        if not sep or not name.strip():
            raise ValueError(f"--set expects NAME=VALUE, got {item!r}")
        try:
            overrides[name.strip()] = float(value)
        except ValueError:
            raise ValueError(f"--set {name.strip()}: {value!r} is not a number") from None
    return overrides

"""Helper: a scenario TOML (the Fig. 12 case, the FMU's default) with its duration replaced (for `ves run`)."""
import re


def default_with_duration(text: str, duration: float) -> str:
    out, n = re.subn(r"(?m)^duration\s*=\s*[0-9.eE+-]+", f"duration = {duration!r}", text, count=1)
    if n != 1:
        raise ValueError("no top-level `duration = ...` line in the default scenario")
    return out

"""Reading a YAML input file (run config, matrix, validation case index) with one-line errors."""

from __future__ import annotations

from pathlib import Path

import yaml

from porescale.errors import ConfigError


def read_yaml(path: str | Path):
    """The parsed content of ``path``; a ConfigError names the file (and the line) when it cannot be
    read as text or is not valid YAML.  An empty file gives None."""
    path = Path(path)
    try:
        return yaml.safe_load(path.read_text())
    except (OSError, UnicodeDecodeError) as exc:
        why = getattr(exc, "strerror", None) or exc
        raise ConfigError([f"{path}: cannot be read as a text file ({why})"]) from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" line {mark.line + 1}" if mark is not None else ""
        raise ConfigError([f"{path}:{where} not valid YAML ({' '.join(str(getattr(exc, 'problem', exc)).split())})"]) \
            from None

"""``porescale examples``: the example configs that ship with porescale.

    porescale examples                               # one line per config: NAME  description
    porescale examples copy [NAME ...] [--to DIR] [--force]

The examples are the repository's ``configs/`` folder, shipped inside the package as
``porescale/example_configs/`` (setup.py); in a checkout or an editable install they are read
from ``configs/`` itself (:func:`porescale.config.examples_dir`).  A NAME is a path below that
folder (``kunz2015/poiseuille.yaml``, with or without ``configs/`` in front and ``.yaml`` at the
end), a folder of them (``kunz2015``) or a file name that only one example has (``poiseuille``).
``copy`` keeps the layout below the folder, so the relative paths between the files (a matrix's
``base``, the case index's ``config``) stay valid, and never replaces an existing file unless
``--force``.

``porescale run configs/NAME`` needs no copy: a config path that does not exist in the working
directory but names an example runs that example (:func:`porescale.config.resolve_config_path`).
"""

from __future__ import annotations

import shutil
import sys
from pathlib import Path

from porescale.errors import ConfigError

#: default destination of ``porescale examples copy``
DEFAULT_DEST = "porescale-examples"
#: the file types listed and copied (the other files of the folder, if any, are not examples)
SUFFIXES = (".yaml", ".yml")


def example_files() -> dict[str, Path]:
    """Every example config: name (the path below the examples folder, ``/``-separated) -> file."""
    from porescale.config import examples_dir

    root = examples_dir()
    if not root.is_dir():
        return {}
    files = sorted(p for p in root.rglob("*") if p.is_file() and p.suffix in SUFFIXES and "__pycache__" not in p.parts)
    return {p.relative_to(root).as_posix(): p for p in files}


def description(path: Path) -> str:
    """The first comment line of a config (without ``#``), or '' if it has none."""
    try:
        with open(path, encoding="utf-8") as f:
            for line in f:
                text = line.strip()
                if text.startswith("#"):
                    text = text.lstrip("#").strip()
                    if text:
                        return text
    except (OSError, UnicodeDecodeError):
        pass
    return ""


def select(names: list[str], files: dict[str, Path]) -> list[str]:
    """The example names that ``names`` select (all for none); a name that selects nothing is a
    ConfigError (one line per such name, with the closest example)."""
    if not names:
        return list(files)
    chosen: list[str] = []
    bad: list[str] = []
    for raw in names:
        name = Path(raw).as_posix().strip("/")
        if name.startswith("configs/"):
            name = name[len("configs/"):]
        hits = [n for n in files if n == name or Path(n).with_suffix("").as_posix() == name]
        if not hits:  # a folder
            hits = [n for n in files if n.startswith(name + "/")]
        if not hits:  # a file name that only one example has
            stem = [n for n in files if Path(n).name == name or Path(n).stem == name]
            hits = stem if len(stem) == 1 else []
            if len(stem) > 1:
                bad.append(f"examples copy {raw}: more than one example has that name: {', '.join(stem)}")
                continue
        if not hits:
            import difflib

            close = difflib.get_close_matches(name, list(files) + sorted({str(Path(n).parent) for n in files}),
                                              n=1, cutoff=0.6)
            bad.append(f"examples copy {raw}: no such example (`porescale examples` lists them)"
                       + (f"; did you mean {close[0]!r}?" if close else ""))
            continue
        chosen += [n for n in hits if n not in chosen]
    if bad:
        raise ConfigError(bad)
    return chosen


# ---------------------------------------------------------------------------------------------
def add_parser(sub) -> None:
    e = sub.add_parser("examples", help="list the example configs that ship with porescale, or copy them here",
                       description="List the example configs that ship with porescale (`porescale run configs/NAME` "
                                   "runs one in any folder), or copy them: `porescale examples copy [NAME ...]`.")
    e.set_defaults(func=cmd_list)
    esub = e.add_subparsers(dest="examples_command")
    c = esub.add_parser("copy", help="copy example configs into a folder (default: all, into ./porescale-examples)")
    c.add_argument("names", nargs="*", metavar="NAME",
                   help="examples to copy: kunz2015/poiseuille.yaml, a folder such as kunz2015, or a file name "
                        "such as poiseuille (default: all)")
    c.add_argument("--to", default=DEFAULT_DEST, metavar="DIR", help=f"destination folder (default: ./{DEFAULT_DEST})")
    c.add_argument("--force", action="store_true", help="replace files that exist in the destination")
    c.set_defaults(func=cmd_copy)


def cmd_list(args) -> int:
    from porescale.config import examples_dir

    files = example_files()
    if not files:
        raise ConfigError([f"{examples_dir()}: no example configs found (a broken installation? reinstall porescale)"])
    width = max(len(n) for n in files)
    for name, path in files.items():
        print(f"{name:<{width}}  {description(path)}".rstrip())
    print(f"{len(files)} example configs in {examples_dir()}; run one with `porescale run configs/NAME` in any "
          f"folder, copy them with `porescale examples copy [NAME ...] [--to DIR]`", file=sys.stderr)
    return 0


def cmd_copy(args) -> int:
    from porescale.preflight import check_output_dir

    files = example_files()
    names = select(args.names, files)
    dest = Path(args.to)
    check_output_dir(dest, "--to")
    copied, skipped = [], []
    for name in names:
        target = dest / name
        if target.exists() and not args.force:
            skipped.append(target)
            continue
        if target.is_dir():
            raise ConfigError([f"--to: {target} is a folder; cannot copy the example {name} onto it"])
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(files[name], target)
        copied.append(target)
    for t in skipped:
        print(f"skipped {t}: exists (--force replaces it)")
    print(f"copied {len(copied)} of {len(names)} example configs into {dest}"
          + (f"; {len(skipped)} existed and were kept (--force replaces them)" if skipped else ""))
    if copied:
        first = next((t for t in copied if t.name == "rotating_disk.yaml"), copied[0])
        print(f"run one: porescale run {first}")
    return 0

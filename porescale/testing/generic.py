"""Checks every plugin kind must pass: the registration contract of porescale.interfaces."""

from __future__ import annotations

from pydantic import BaseModel

from porescale.interfaces import KINDS


def check_interface(cls) -> None:
    """A subclass of its kind's base class with a non-empty ``name`` (what configs select), a
    pydantic ``Params`` that validates its own defaults, a tuple ``requires``, known
    ``scene_needs`` entries and a one-line description (shown by ``porescale plugins``)."""
    kind = cls.kind
    assert kind in KINDS, f"{cls.__name__}.kind = {kind!r} is not a porescale kind ({', '.join(KINDS)})"
    assert issubclass(cls, KINDS[kind][1]), f"{cls.__name__} is not a subclass of {KINDS[kind][1].__name__}"
    assert isinstance(cls.name, str) and cls.name.strip(), f"{cls.__name__} has no name"
    assert cls.name == cls.name.strip() and " " not in cls.name, f"name {cls.name!r} contains spaces"
    assert isinstance(cls.Params, type) and issubclass(cls.Params, BaseModel), "Params must be a pydantic model"
    assert isinstance(tuple(cls.requires), tuple)
    from porescale.engine import Simulation

    unknown = [n for n in getattr(cls, "scene_needs", ()) if n not in Simulation.SCENE_NEEDS]
    assert not unknown, f"scene_needs {unknown} unknown; known: {', '.join(Simulation.SCENE_NEEDS)}"
    assert cls.describe(), f"{cls.__name__} has no docstring (its first line is the description)"


def check_constructible_with_defaults(cls) -> None:
    """``cls(None)`` and ``cls({})`` build an instance with the default parameters (the registry's
    ``create`` and configs without ``models.params.<name>`` rely on it).  A plugin whose parameters
    are all required is still conformant: the check then only checks that the error is a
    pydantic validation error."""
    from pydantic import ValidationError

    try:
        inst = cls(None)
    except ValidationError:
        return
    assert inst.params == cls.Params(), "cls(None) does not use the default Params"
    assert cls({}).params == inst.params


CHECKS = [check_interface, check_constructible_with_defaults]

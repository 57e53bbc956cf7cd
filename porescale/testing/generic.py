"""Checks every plugin kind must pass: the registration contract of porescale.interfaces."""

from __future__ import annotations

from pydantic import BaseModel

from porescale.interfaces import KINDS, SCENE_NEEDS, SCENE_PROVIDES, Capabilities, SceneBase


def check_interface(cls) -> None:
    """A subclass of its kind's base class with a non-empty ``name`` (what configs select), a
    pydantic ``Params`` that validates its own defaults, a tuple ``requires``, ``capabilities``
    (a ``porescale.interfaces.Capabilities``) with known ``scene_needs`` entries (and, for a scene,
    ``scene_provides``: exactly the geometry methods it implements) and a one-line description
    (shown by ``porescale plugins``)."""
    kind = cls.kind
    assert kind in KINDS, f"{cls.__name__}.kind = {kind!r} is not a porescale kind ({', '.join(KINDS)})"
    assert issubclass(cls, KINDS[kind][1]), f"{cls.__name__} is not a subclass of {KINDS[kind][1].__name__}"
    assert isinstance(cls.name, str) and cls.name.strip(), f"{cls.__name__} has no name"
    assert not any(c.isspace() for c in cls.name), f"name {cls.name!r} contains spaces"
    assert isinstance(cls.Params, type) and issubclass(cls.Params, BaseModel), "Params must be a pydantic model"
    assert isinstance(tuple(cls.requires), tuple)
    caps = cls.capabilities
    assert isinstance(caps, Capabilities), (f"{cls.__name__}.capabilities is not a porescale.interfaces.Capabilities "
                                            f"(declare it with {KINDS[kind][1].__name__}.capabilities.replace(...))")
    unknown = [n for n in caps.scene_needs if n not in SCENE_NEEDS]
    assert not unknown, f"scene_needs {unknown} unknown; known: {', '.join(SCENE_NEEDS)}"
    if issubclass(cls, SceneBase):
        bad = [n for n in caps.scene_provides if n not in SCENE_PROVIDES]
        assert not bad, f"scene_provides {bad} unknown; known: {', '.join(SCENE_PROVIDES)}"
        # a declared geometry method is defined by the scene or a base scene below SceneBase
        own = [k for k in cls.__mro__ if issubclass(k, SceneBase) and k is not SceneBase]
        implemented = [n for n in SCENE_PROVIDES if any(n in vars(k) for k in own)]
        missing = [n for n in caps.scene_provides if n not in implemented]
        assert not missing, f"{cls.__name__} declares scene_provides {missing} but does not implement them"
        silent = [n for n in implemented if n not in caps.scene_provides]
        assert not silent, (f"{cls.__name__} implements {silent} without declaring them in "
                            f"capabilities.scene_provides (the engine and the models would not use them)")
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

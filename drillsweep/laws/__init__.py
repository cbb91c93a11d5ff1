"""The bit-rock laws, one module each, and the registry that names them.

``make_law("improved", n_rows=12)`` builds a law from its name and options. A new law
is one module (a frozen dataclass subclassing ``BitRockLaw``, with its kernel functions)
and one config file ``conf/model/<name>.yaml``; ``register_law(LawClass)`` makes it known
to ``simulate()`` and the sweep (``config.register_law_config`` gives it a structured
config of its fields, for a law whose config is not a file of ``conf/``).
"""

from dataclasses import fields

from ..validation import ParameterError, check_choice
from .base import BitRockLaw, StationaryDrilling
from .improved import ImprovedLaw
from .original import OriginalLaw

LAWS: dict[str, type] = {}


def register_law(law_class: type) -> type:
    """Make ``law_class`` (a frozen dataclass subclassing BitRockLaw) known by its name."""
    if not (isinstance(law_class, type) and issubclass(law_class, BitRockLaw)):
        raise TypeError(f"{law_class!r} is not a subclass of BitRockLaw")
    LAWS[law_class.name] = law_class
    return law_class


def law_option_names(name: str) -> set[str]:
    """The options (dataclass fields) of the law ``name``."""
    check_choice("model", name, tuple(LAWS))
    return {spec.name for spec in fields(LAWS[name])}


def make_law(name: str, **options) -> BitRockLaw:
    """The law ``name`` with ``options``; an unknown name or option names the field."""
    known = law_option_names(name)
    for key, value in options.items():
        if key not in known:
            allowed = ", ".join(sorted(known)) or "none"
            raise ParameterError(f"model.{key}", value, f"an option of the {name} law: {allowed}")
    return LAWS[name](**options)


for _law in (OriginalLaw, ImprovedLaw):
    LAWS[_law.name] = _law

__all__ = [
    "LAWS",
    "BitRockLaw",
    "ImprovedLaw",
    "OriginalLaw",
    "StationaryDrilling",
    "law_option_names",
    "make_law",
    "register_law",
]

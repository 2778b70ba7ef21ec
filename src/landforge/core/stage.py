"""The stage contract: typed, bounded, documented parameters and a declared layer contract.

A stage is a frozen, keyword-only dataclass whose fields are its parameters, each
``Annotated`` with a :class:`Param` giving its doc line, unit and bounds. It
declares the layers it reads and writes in ``uses`` (or, when they depend on its
parameters, by overriding :meth:`Stage.layer_uses`) and implements
:meth:`Stage.apply`, which returns a new :class:`~landforge.core.terrain.Terrain`
and never mutates its input. Constructor arguments are stored as given (no logic
in ``__init__``); :meth:`Stage.from_params` validates them.
"""

from __future__ import annotations

import dataclasses
import enum
import typing
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Annotated, Any, ClassVar, Literal, get_args, get_origin

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, create_model

from landforge.core.errors import ParameterError
from landforge.core.rng import step_rng
from landforge.core.terrain import RasterDomain, Terrain

__all__ = [
    "Context",
    "Intent",
    "LayerUse",
    "Param",
    "ParamInfo",
    "Stage",
    "format_validation_error",
]


class Intent(StrEnum):
    """How a stage uses a layer."""

    READ = "read"
    WRITE = "write"
    READWRITE = "readwrite"


@dataclass(frozen=True, slots=True)
class LayerUse:
    """One entry of a stage's layer contract.

    Parameters
    ----------
    name : str
        The layer name as the stage sees it (a recipe may rename it).
    intent : Intent
        Whether the stage reads it, writes it, or both.
    doc : str
        What the stage does with it.
    optional : bool
        For reads: the stage works without it.
    """

    name: str
    intent: Intent
    doc: str = ""
    optional: bool = False

    @property
    def reads(self) -> bool:
        """True if the layer is read."""
        return self.intent in (Intent.READ, Intent.READWRITE)

    @property
    def writes(self) -> bool:
        """True if the layer is written."""
        return self.intent in (Intent.WRITE, Intent.READWRITE)


@dataclass(frozen=True, slots=True)
class Param:
    """Metadata of one stage parameter, attached with ``Annotated[type, Param(...)]``.

    Parameters
    ----------
    doc : str
        One line saying what the parameter does.
    unit : str, optional
        Physical unit (``"m"``, ``"m/step"``, ``"1"``); None for counts, names and choices.
    ge, le, gt, lt : float, optional
        Inclusive and exclusive bounds for numbers (and for each item of a tuple).

    Examples
    --------
    >>> from typing import Annotated
    >>> Octaves = Annotated[int, Param("Number of octaves.", ge=1, le=16)]
    """

    doc: str
    unit: str | None = None
    ge: float | None = None
    le: float | None = None
    gt: float | None = None
    lt: float | None = None

    def bounds_text(self) -> str:
        """Human-readable allowed range, e.g. ``'1 <= x <= 16'``; empty if unbounded."""
        lo = (
            f"{_num(self.ge)} <= "
            if self.ge is not None
            else (f"{_num(self.gt)} < " if self.gt is not None else "")
        )
        hi = (
            f" <= {_num(self.le)}"
            if self.le is not None
            else (f" < {_num(self.lt)}" if self.lt is not None else "")
        )
        return f"{lo}x{hi}" if (lo or hi) else ""


def _num(v: float | None) -> str:
    if v is None:
        return ""
    return str(int(v)) if float(v).is_integer() and abs(v) < 1e15 else repr(float(v))


@dataclass(frozen=True, slots=True)
class ParamInfo:
    """Introspected description of one parameter (drives the CLI, schema and docs)."""

    name: str
    annotation: Any
    default: Any
    param: Param
    choices: tuple[str, ...] | None = None

    @property
    def type_name(self) -> str:
        """A short type name for display: ``int``, ``float``, ``choice``, ``tuple[float, 2]``."""
        ann = self.annotation
        if self.choices is not None:
            return "choice"
        if get_origin(ann) is tuple:
            args = get_args(ann)
            if len(args) == 2 and args[1] is Ellipsis:
                return f"tuple[{args[0].__name__}, ...]"
            return f"tuple[{args[0].__name__}, {len(args)}]"
        if get_origin(ann) in (typing.Union, getattr(__import__("types"), "UnionType", None)):
            return " | ".join(getattr(a, "__name__", str(a)) for a in get_args(ann))
        return getattr(ann, "__name__", str(ann))

    def allowed_text(self) -> str:
        """What values are allowed, in words."""
        if self.choices is not None:
            return "one of " + ", ".join(self.choices)
        b = self.param.bounds_text()
        return f"{self.type_name} with {b}" if b else self.type_name


def _to_plain(value: Any) -> Any:
    """Convert a parameter value to plain TOML/JSON types (enums to str, tuples to lists,
    dataclass items of a table-list parameter to tables)."""
    if isinstance(value, enum.Enum):
        return value.value
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: _to_plain(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, tuple | list):
        return [_to_plain(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    return value


def _noop_progress(fraction: float, message: str | None = None) -> None:
    return None


@dataclass
class Context:
    """Per-step execution context handed to :meth:`Stage.apply`.

    Parameters
    ----------
    rng : numpy.random.Generator
        The step's own generator; all randomness must come from it.
    step_id : str
        The id of the step in its recipe.
    seed : int
        The recipe's root seed.
    progress : callable
        ``progress(fraction, message=None)`` with ``fraction`` in [0, 1].

    Examples
    --------
    >>> ctx = Context.for_step(42, "base")
    >>> int(ctx.rng.integers(1000)) == int(Context.for_step(42, "base").rng.integers(1000))
    True
    """

    rng: np.random.Generator
    step_id: str = "step"
    seed: int = 0
    progress: Callable[..., None] = field(default=_noop_progress)

    @classmethod
    def for_step(
        cls, seed: int, step_id: str, progress: Callable[..., None] | None = None
    ) -> Context:
        """The context of step ``step_id`` under root ``seed``."""
        return cls(step_rng(seed, step_id), step_id, seed, progress or _noop_progress)

    def kernel_seed(self) -> int:
        """A 31-bit integer seed for kernels that take one, drawn from :attr:`rng`."""
        return int(self.rng.integers(0, 2**31 - 1))


class Stage:
    """Base class of every stage.

    Subclasses are frozen keyword-only dataclasses registered with
    :func:`landforge.core.registry.register_stage`.
    """

    id: ClassVar[str] = ""
    uses: ClassVar[tuple[LayerUse, ...]] = ()
    coordinate_based: ClassVar[bool] = False
    """True if output depends only on world coordinates (a window of a larger domain
    equals the same window generated alone)."""
    needs: ClassVar[tuple[str, ...]] = ()
    """Products of earlier steps this stage needs besides layers, by name (such as
    ``"polygon_mesh"``; the objects ride in ``terrain.attrs``); recipe validation checks
    the order."""
    provides: ClassVar[tuple[str, ...]] = ()
    """Products this stage makes besides layers, for later steps' :attr:`needs`."""

    def needed(self) -> tuple[str, ...]:
        """The products this instance needs (defaults to the class-level ``needs``)."""
        return type(self).needs

    def provided(self) -> tuple[str, ...]:
        """The products this instance makes (defaults to the class-level ``provides``)."""
        return type(self).provides

    def layer_uses(self) -> tuple[LayerUse, ...]:
        """The layer contract of this instance (defaults to the class-level ``uses``)."""
        return type(self).uses

    def reads(self) -> tuple[str, ...]:
        """Names of required layers this stage reads."""
        return tuple(u.name for u in self.layer_uses() if u.reads and not u.optional)

    def writes(self) -> tuple[str, ...]:
        """Names of the layers this stage writes."""
        return tuple(u.name for u in self.layer_uses() if u.writes)

    def apply(self, terrain: Terrain, ctx: Context) -> Terrain:
        """Return a new terrain with this stage's layers written. Never mutates ``terrain``."""
        raise NotImplementedError(f"{type(self).__name__}.apply")

    # ---- parameters -------------------------------------------------------------------

    @classmethod
    def params(cls) -> tuple[ParamInfo, ...]:
        """Introspected parameters, in declaration order."""
        return _params_of(cls)

    @classmethod
    def doc_line(cls) -> str:
        """The first line of the class docstring."""
        return (cls.__doc__ or "").strip().splitlines()[0] if cls.__doc__ else ""

    @classmethod
    def param_model(cls) -> type[BaseModel]:
        """The pydantic model that validates this stage's parameters."""
        return _model_of(cls)

    @classmethod
    def json_schema(cls) -> dict[str, Any]:
        """JSON Schema of the stage's parameters."""
        schema = cls.param_model().model_json_schema()
        schema["title"] = cls.id or cls.__name__
        schema["description"] = cls.doc_line()
        return schema

    @classmethod
    def from_params(cls, params: Mapping[str, Any], *, step: str | None = None) -> Stage:
        """Validate ``params`` and construct the stage.

        Raises
        ------
        ParameterError
            Naming the step, the key, the value given and what is allowed.

        Examples
        --------
        >>> from landforge.core.registry import get_stage
        >>> get_stage("noise.fbm").from_params({"octaves": 4}).octaves
        4
        """
        model = cls.param_model()
        try:
            validated = model.model_validate(dict(params))
        except ValidationError as exc:
            raise format_validation_error(cls, exc, params, step) from None
        values = {name: getattr(validated, name) for name in model.model_fields}
        stage = cls(**values)
        try:
            stage.check()
        except ParameterError as exc:
            if step is None:
                raise
            raise ParameterError(exc.detail, step=step, key=exc.key) from None
        return stage

    def check(self) -> None:
        """Raise :class:`ParameterError` for parameter combinations that per-field bounds
        cannot express (e.g. ``min >= max``). Called by :meth:`from_params`; no-op by default.
        """
        return None

    def check_domain(self, domain: RasterDomain) -> None:
        """Raise :class:`ParameterError` for parameters that cannot work on ``domain``
        (e.g. an emitter placed outside it). Called by recipe validation, before any step
        runs; no-op by default."""
        return None

    def to_params(self) -> dict[str, Any]:
        """Parameter values as plain TOML/JSON types."""
        return {p.name: _to_plain(getattr(self, p.name)) for p in self.params()}

    def describe(self) -> str:
        """``id(param=value, ...)``, for provenance lines."""
        inner = ", ".join(f"{k}={v!r}" for k, v in self.to_params().items())
        return f"{self.id}({inner})"


def _choices(ann: Any) -> tuple[str, ...] | None:
    if isinstance(ann, type) and issubclass(ann, enum.Enum):
        return tuple(str(m.value) for m in ann)
    if get_origin(ann) is Literal:
        return tuple(str(a) for a in get_args(ann))
    return None


_PARAMS: dict[type, tuple[ParamInfo, ...]] = {}
_MODELS: dict[type, type[BaseModel]] = {}


def _params_of(cls: type[Stage]) -> tuple[ParamInfo, ...]:
    if cls not in _PARAMS:
        _PARAMS[cls] = _introspect(cls)
    return _PARAMS[cls]


def _introspect(cls: type[Stage]) -> tuple[ParamInfo, ...]:
    if not dataclasses.is_dataclass(cls):
        raise TypeError(f"{cls.__name__} must be a dataclass")
    hints = typing.get_type_hints(cls, include_extras=True)
    out = []
    for f in dataclasses.fields(cls):
        hint = hints[f.name]
        if get_origin(hint) is not Annotated:
            raise TypeError(f"{cls.__name__}.{f.name} must be Annotated[type, Param(...)]")
        base, *extras = get_args(hint)
        meta = next((e for e in extras if isinstance(e, Param)), None)
        if meta is None:
            raise TypeError(f"{cls.__name__}.{f.name} has no Param(...) annotation")
        if f.default is dataclasses.MISSING:
            raise TypeError(f"{cls.__name__}.{f.name} needs a default value")
        out.append(ParamInfo(f.name, base, f.default, meta, _choices(base)))
    return tuple(out)


def _field_for(p: ParamInfo) -> tuple[Any, Any]:
    meta = p.param
    bounds = {k: getattr(meta, k) for k in ("ge", "le", "gt", "lt") if getattr(meta, k) is not None}
    ann = p.annotation
    extra: dict[str, Any] = {}
    if ann in (int, float, bool, str):
        extra["strict"] = True
    if ann is float:
        extra["allow_inf_nan"] = False
    if get_origin(ann) is tuple and dataclasses.is_dataclass(get_args(ann)[0]):
        # a list of tables (e.g. emitters): each item validated as its dataclass, whose
        # fields carry their own bounds
        pass
    elif get_origin(ann) is tuple:
        # bounds apply to each item
        args = get_args(ann)
        item = args[0]
        # items that are themselves tuples (polylines: tuples of points) come from TOML
        # and JSON as lists, which strict mode refuses; their own items are validated
        strict = get_origin(item) is not tuple
        item_ann = (
            Annotated[item, Field(strict=strict, **bounds)]
            if bounds
            else Annotated[item, Field(strict=strict)]
        )
        if len(args) == 2 and args[1] is Ellipsis:
            ann = tuple[item_ann, ...]  # type: ignore[valid-type]
        else:
            ann = tuple[tuple(item_ann for _ in args)]  # type: ignore[misc]
        bounds = {}
    description = meta.doc + (f" [{meta.unit}]" if meta.unit else "")
    return (ann, Field(p.default, description=description, **bounds, **extra))


def _model_of(cls: type[Stage]) -> type[BaseModel]:
    if cls not in _MODELS:
        _MODELS[cls] = _build_model(cls)
    return _MODELS[cls]


def _build_model(cls: type[Stage]) -> type[BaseModel]:
    fields = {p.name: _field_for(p) for p in _params_of(cls)}
    name = "".join(
        part.capitalize() for part in (cls.id or cls.__name__).replace(".", "_").split("_")
    )
    return create_model(  # type: ignore[call-overload,no-any-return]
        name or cls.__name__, __config__=ConfigDict(extra="forbid"), **fields
    )


def format_validation_error(
    cls: type[Stage], exc: ValidationError, params: Mapping[str, Any], step: str | None
) -> ParameterError:
    """Turn the first pydantic error into a one-line :class:`ParameterError`."""
    err = exc.errors()[0]
    loc = err.get("loc", ())
    key = str(loc[0]) if loc else "?"
    infos = {p.name: p for p in cls.params()}
    if len(loc) >= 3 and isinstance(loc[1], int) and key in infos:  # a field of a table item
        item = params.get(key, ())
        table = item[loc[1]] if isinstance(item, list | tuple) and loc[1] < len(item) else {}
        name = table.get("name") if isinstance(table, Mapping) else None
        which = f"{key}[{loc[1]}]" + (f" ({name!r})" if name else "")
        field = ".".join(str(x) for x in loc[2:])
        value = table.get(loc[2], "<missing>") if isinstance(table, Mapping) else "<missing>"
        return ParameterError(
            f"{which}: {field} = {value!r} is not allowed: {err.get('msg', '')}",
            step=step,
            key=f"{key}[{loc[1]}].{field}",
        )
    if err["type"] == "extra_forbidden":
        from difflib import get_close_matches

        close = get_close_matches(key, list(infos), n=3)
        hint = f"; did you mean {', '.join(close)}?" if close else ""
        allowed = ", ".join(infos) or "no parameters"
        return ParameterError(
            f"unknown parameter for {cls.id} (allowed: {allowed}){hint}", step=step, key=key
        )
    value = params.get(key, "<missing>")
    info = infos.get(key)
    allowed = info.allowed_text() if info is not None else err.get("msg", "")
    unit = f" {info.param.unit}" if info is not None and info.param.unit else ""
    return ParameterError(
        f"value {value!r} is not allowed; expected {allowed}{unit}", step=step, key=key
    )

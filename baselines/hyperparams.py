"""Hyperparameter files in rl-zoo3's YAML format: loading, validation, safe parsing.

A file maps env ids to a mapping of settings (see ``baselines/hyperparams/ppo.yml``):
``n_envs``, ``n_timesteps``, ``policy``, ``policy_kwargs`` (a string such as
``"dict(net_arch=[64, 64])"``), ``normalize`` (``true``/``false`` or a ``dict(...)`` string of
``VecNormalize`` arguments), ``env_kwargs`` (a mapping) and the algorithm's own arguments
(``n_steps``, ``batch_size``, ``gamma``, ``learning_rate``, ``ent_coef``, ...).
``env_wrapper`` is rl-zoo3's: a dotted class name, or a list of names and one-key mappings
``{name: kwargs}``, applied in order around each env; only classes under
:data:`WRAPPER_MODULES` are accepted, since importing a module runs its code.
``learning_rate`` and ``clip_range`` may be ``"lin_<value>"``: decay linearly to zero.

Files are read with PyYAML's ``safe_load`` (the ``rl`` extra brings PyYAML, as it brings
stable-baselines3; rl-zoo3 reads the same files with it).

``policy_kwargs`` strings are never passed to ``eval``: :func:`parse_kwargs_string` walks the
Python syntax tree and accepts only literals, lists, tuples, dicts, ``dict(key=...)`` calls
and a fixed set of names (``nn.ReLU``, ``nn.Tanh``, ... resolved to ``torch.nn`` classes).
"""

from __future__ import annotations

import ast
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

SPECIAL_KEYS = (
    "n_envs",
    "n_timesteps",
    "policy",
    "policy_kwargs",
    "normalize",
    "env_kwargs",
    "env_wrapper",
)
"""Keys handled by the training script itself; all others go to the algorithm."""

ACTIVATIONS = ("ReLU", "Tanh", "ELU", "LeakyReLU", "SiLU", "GELU")
"""``torch.nn`` activation classes a ``policy_kwargs`` string may name as ``nn.<Name>``."""


class HyperparamsError(ValueError):
    """A hyperparameter file or value is invalid; the message says where and how to fix it."""


# ------------------------------------------------------------------------------ reading


def load_file(path: str | Path) -> dict[str, dict[str, Any]]:
    """Read a hyperparameter file: ``{env_id: {key: value}}``.

    Raises:
        HyperparamsError: if the file is missing, malformed, or not a mapping of mappings.
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise HyperparamsError(
            f"{path}: cannot read hyperparameter file ({exc.strerror or exc});"
            f" pass --conf an existing .yml file"
        ) from None
    try:
        import yaml  # type: ignore[import-untyped, unused-ignore]
    except ImportError:
        raise HyperparamsError(
            f"{path}: reading hyperparameter files needs PyYAML; pip install 'hvff-gym[rl]'"
        ) from None
    try:
        data: Any = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise HyperparamsError(f"{path}: not valid YAML: {exc}") from None
    if not isinstance(data, dict) or not all(isinstance(v, dict) for v in data.values()):
        raise HyperparamsError(
            f"{path}: expected a mapping of env ids to mappings of "
            f"hyperparameters, as in baselines/hyperparams/ppo.yml"
        )
    return {str(k): dict(v) for k, v in data.items()}


# ------------------------------------------------------------------------------ safe parsing


def _resolve_name(node: ast.expr, where: str) -> Any:
    if (
        isinstance(node, ast.Attribute)
        and isinstance(node.value, ast.Name)
        and node.value.id == "nn"
        and node.attr in ACTIVATIONS
    ):
        import torch.nn

        return getattr(torch.nn, node.attr)
    if isinstance(node, ast.Name) and node.id in ("True", "False", "None"):
        return {"True": True, "False": False, "None": None}[node.id]
    shown = ast.unparse(node)
    raise HyperparamsError(
        f"{where}: name {shown!r} is not allowed; use literals, dict(...), "
        f"[...] and nn.<{'|'.join(ACTIVATIONS)}>"
    )


def _literal(node: ast.expr, where: str) -> Any:
    if isinstance(node, ast.Constant) and isinstance(
        node.value, (int, float, str, bool, type(None))
    ):
        return node.value
    if (
        isinstance(node, ast.UnaryOp)
        and isinstance(node.op, (ast.USub, ast.UAdd))
        and isinstance(node.operand, ast.Constant)
        and isinstance(node.operand.value, (int, float))
    ):
        return -node.operand.value if isinstance(node.op, ast.USub) else node.operand.value
    if isinstance(node, ast.List):
        return [_literal(e, where) for e in node.elts]
    if isinstance(node, ast.Tuple):
        return tuple(_literal(e, where) for e in node.elts)
    if isinstance(node, ast.Dict):
        if any(k is None for k in node.keys):
            raise HyperparamsError(f"{where}: '**' unpacking is not allowed")
        return {
            _literal(k, where): _literal(v, where)  # type: ignore[arg-type]
            for k, v in zip(node.keys, node.values, strict=True)
        }
    if isinstance(node, ast.Call):
        if not (isinstance(node.func, ast.Name) and node.func.id == "dict") or node.args:
            raise HyperparamsError(
                f"{where}: only dict(key=value, ...) calls are allowed, got {ast.unparse(node)!r}"
            )
        if any(kw.arg is None for kw in node.keywords):
            raise HyperparamsError(f"{where}: '**' unpacking is not allowed")
        return {str(kw.arg): _literal(kw.value, where) for kw in node.keywords}
    return _resolve_name(node, where)


def parse_kwargs_string(
    value: str | Mapping[str, Any] | None, where: str = "policy_kwargs"
) -> dict[str, Any]:
    """Turn an rl-zoo style ``"dict(net_arch=[64, 64], activation_fn=nn.Tanh)"`` into a dict.

    A mapping is returned as a dict, None as ``{}``. Nothing is evaluated: see the module
    docstring for what is accepted.

    Raises:
        HyperparamsError: for a syntax error or anything outside the accepted forms.
    """
    if value is None:
        return {}
    if isinstance(value, Mapping):
        return dict(value)
    if not isinstance(value, str):
        raise HyperparamsError(
            f'{where}: expected a string such as "dict(net_arch=[64, 64])", got {value!r}'
        )
    try:
        tree = ast.parse(value.strip(), mode="eval")
    except SyntaxError as exc:
        raise HyperparamsError(f"{where}: not a Python expression ({exc.msg}): {value!r}") from None
    result = _literal(tree.body, where)
    if not isinstance(result, dict):
        raise HyperparamsError(f"{where}: expected dict(...) or {{...}}, got {value!r}")
    return result


def schedule(value: Any, where: str) -> float | Callable[[float], float]:
    """A number, or ``"lin_<x>"``: a schedule decaying linearly from x to 0 (rl-zoo's form)."""
    if isinstance(value, str):
        if value.startswith("lin_"):
            try:
                start = float(value[4:])
            except ValueError:
                raise HyperparamsError(
                    f"{where}: bad linear schedule {value!r}; write e.g. lin_3.0e-4"
                ) from None
            return _Linear(start)
        try:
            return float(value)  # PyYAML reads 3e-4 (no dot) as a string
        except ValueError:
            raise HyperparamsError(
                f"{where}: expected a number or 'lin_<number>', got {value!r}"
            ) from None
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return float(value)
    raise HyperparamsError(f"{where}: expected a number or 'lin_<number>', got {value!r}")


class _Linear:
    """``progress_remaining * start`` (SB3 passes progress remaining, 1 -> 0); picklable."""

    def __init__(self, start: float) -> None:
        self.start = start

    def __call__(self, progress_remaining: float) -> float:
        return progress_remaining * self.start

    def __repr__(self) -> str:
        return f"lin_{self.start:g}"


WRAPPER_MODULES = ("hvff_gym.", "gymnasium.wrappers.")
"""Module prefixes that an ``env_wrapper`` class may come from."""


def parse_env_wrappers(value: Any) -> list[tuple[type, dict[str, Any]]]:
    """rl-zoo3's ``env_wrapper`` value as ``[(wrapper class, kwargs), ...]``, in order.

    Raises:
        HyperparamsError: for a malformed entry, a module outside :data:`WRAPPER_MODULES`,
            or a name that does not import.
    """
    import importlib

    if value is None:
        return []
    entries = value if isinstance(value, list) else [value]
    out: list[tuple[type, dict[str, Any]]] = []
    for entry in entries:
        kwargs: dict[str, Any] = {}
        if isinstance(entry, str):
            name = entry
        elif isinstance(entry, Mapping) and len(entry) == 1:
            name, raw = next(iter(entry.items()))
            if not isinstance(raw, (Mapping, type(None))):
                raise HyperparamsError(
                    f"env_wrapper: the arguments of {name!r} must be a mapping, got {raw!r}"
                )
            kwargs = dict(raw or {})
        else:
            raise HyperparamsError(
                f"env_wrapper: each entry must be 'module.Class' or "
                f"{{'module.Class': {{kwargs}}}}, got {entry!r}"
            )
        if not isinstance(name, str) or not name.startswith(WRAPPER_MODULES):
            raise HyperparamsError(
                f"env_wrapper: {name!r} is not under {WRAPPER_MODULES}; "
                f"only those modules are imported from a file"
            )
        module_name, _, attr = name.rpartition(".")
        try:
            cls = getattr(importlib.import_module(module_name), attr)
        except (ImportError, AttributeError) as exc:
            raise HyperparamsError(f"env_wrapper: cannot import {name!r} ({exc})") from None
        if not isinstance(cls, type):
            raise HyperparamsError(f"env_wrapper: {name!r} is not a class")
        out.append((cls, kwargs))
    return out

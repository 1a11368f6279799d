"""The shipped YAML configs, and reading a YAML file with one-line errors.

The shipped files are trajgen's package data ``trajgen/configs/*.yaml``, found through
:mod:`importlib.resources`, so they are the same from a source checkout, an editable install and a wheel
(in the repository ``trajgen/configs`` links to the top-level ``configs/`` folder that holds them).
"""

from __future__ import annotations

import functools
import os
import re
from importlib import resources
from pathlib import Path

from trajgen.errors import InputError


def config_path(name: str) -> Path:
    """Path of a shipped config file.

    Parameters
    ----------
    name : str
        A file of the shipped ``configs/`` folder, e.g. ``"wrist.yaml"``, ``"servos.yaml"``, ``"demo.yaml"``.

    Returns
    -------
    pathlib.Path
        The installed file (the package's data is on disk: trajgen is not imported from a zip).

    Examples
    --------
    >>> from trajgen.io import config_path
    >>> config_path("wrist.yaml").name
    'wrist.yaml'
    """
    folder = Path(str(resources.files("trajgen") / "configs"))
    path = folder / name
    if not path.is_file():
        shipped = sorted(p.name for p in folder.glob("*.yaml"))
        raise InputError(f"no shipped config named {name!r} in {folder}: choose one of {', '.join(shipped)}")
    return path


def read_yaml(path, what: str, source: str | None = None):
    """The parsed YAML document at ``path``; a missing file, one that is not a regular file (``/dev/null``, a
    pipe), bytes that are not UTF-8, YAML syntax errors and the documents ``yaml_document`` refuses each
    raise one :class:`~trajgen.errors.InputError` line naming ``what`` (e.g. "wrist config") and the file (a
    syntax error, and a refused document, starts with ``source``, by default ``what`` and the file)."""
    if not isinstance(path, (str, os.PathLike)):
        raise InputError(f"{what} must be the path of a YAML file (a str or pathlib.Path), got {type(path).__name__}")
    path = Path(path)
    if path.is_dir():
        raise InputError(f"{what} {path} is a folder: give the path of a YAML file")
    if not path.exists():
        raise InputError(f"{what} {path} does not exist: give the path of a YAML file")
    if not path.is_file():
        raise InputError(f"{what} {path} is {_file_kind(path)}, not a regular file: give the path of a YAML file")
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise InputError(f"{what} {path} is not UTF-8 text (byte {exc.start}): save it as UTF-8") from None
    except OSError as exc:
        raise InputError(f"cannot read {what} {path}: {exc.strerror}") from None
    return yaml_document(text, f"{what} {path}" if source is None else source)


def _file_kind(path: Path) -> str:
    """What a path that exists but is neither a folder nor a regular file is, for a message."""
    import stat

    try:
        mode = path.stat().st_mode
    except OSError:
        return "a file that cannot be examined"
    for test, kind in ((stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"),
                       (stat.S_ISFIFO, "a named pipe"), (stat.S_ISSOCK, "a socket")):
        if test(mode):
            return kind
    return "a special file"


#: a number with an exponent but no dot or no sign in it (1e9, 1.7e9, 5e-1): a float in YAML 1.2, which PyYAML
#: (YAML 1.1, whose floats need both) would read as a string
EXPONENT_FLOAT = re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$")
#: the most values (scalars, lists and mappings) a YAML document may hold once its aliases are expanded, each
#: ``*name`` counted as all that its anchor ``&name`` holds. The largest waypoint file trajgen plans, 10⁴
#: waypoints, holds about 2·10⁵ (a 3×3 matrix, a time and a label each); a few lines of nested aliases (an
#: "alias bomb") expand to 10⁹ and more, which any reader of the document (a check, a message, a label) would
#: walk for minutes or run out of memory on. Beyond this the document is refused before anything is built.
MAX_YAML_VALUES = 1_000_000
#: the deepest nesting of lists and mappings a YAML document may have (a waypoint file's is 5: the file, its
#: waypoints, a waypoint, its matrix, a row)
MAX_YAML_DEPTH = 100
#: the YAML tag of a merge key (``<<: *defaults``)
_MERGE_TAG = "tag:yaml.org,2002:merge"
#: the YAML tag of a value key (``=``), which PyYAML reads as the text "="
_VALUE_TAG = "tag:yaml.org,2002:value"


class _Refused(Exception):
    """A document the checked loaders refuse (too large once expanded, too deep, a key given twice): one line,
    without the source, which :func:`yaml_document` puts in front."""


def _line(node) -> str:
    mark = getattr(node, "start_mark", None)
    return f"line {mark.line + 1}" if mark is not None else "an unknown line"


def _check_expansion(root) -> None:
    """Refuse a composed document whose expansion (every alias repeated in full) holds more than
    :data:`MAX_YAML_VALUES` values or nests deeper than :data:`MAX_YAML_DEPTH`, or that holds itself (``&a
    [*a]``). Each distinct list and mapping is visited once (sizes memoised, no recursion), so even an alias
    bomb is measured in a fraction of the time its text took to read."""
    import yaml

    if not isinstance(root, (yaml.MappingNode, yaml.SequenceNode)):
        return
    scalar, mapping = yaml.ScalarNode, yaml.MappingNode
    size, depth, ancestors = {}, {}, set()
    stack = [(root, None)]
    while stack:
        node, inner = stack.pop()
        key = id(node)
        if inner is None:  # first met: measure what is inside it first
            if key in size:
                continue
            if key in ancestors:
                raise _Refused(f"the value anchored at {_line(node)} holds an alias of itself, which would repeat "
                               "without end: write the value out instead of that alias")
            kids = [n for pair in node.value for n in pair] if node.__class__ is mapping else node.value
            inner = [k for k in kids if k.__class__ is not scalar]
            ancestors.add(key)
            stack.append((node, (len(kids) - len(inner), inner)))
            stack.extend((k, None) for k in inner if id(k) not in size)
        else:  # everything inside it measured
            ancestors.discard(key)
            leaves, inner = inner
            size[key] = 1 + leaves + sum(size[id(k)] for k in inner)
            depth[key] = 1 + max((depth[id(k)] for k in inner), default=1 if leaves else 0)
    if size[id(root)] > MAX_YAML_VALUES:
        raise _Refused(f"the YAML expands to {size[id(root)]:,} values, more than the {MAX_YAML_VALUES:,} a trajgen "
                       "file may hold (each alias *name repeats all that its anchor &name holds): write the values "
                       "out, or use fewer aliases of large anchors")
    if depth[id(root)] > MAX_YAML_DEPTH:
        raise _Refused(f"the YAML nests {depth[id(root)]} levels deep, more than the {MAX_YAML_DEPTH} a trajgen file "
                       "may have: flatten the lists and mappings inside one another")


class _Checks:
    """What the safe loaders add to PyYAML's: a document is measured (:func:`_check_expansion`) before
    anything is built from it, and a mapping that gives a key twice is refused (PyYAML would keep the last
    value), naming the key and both places. Keys a merge (``<<: *defaults``) brings in may be overridden by
    the mapping's own: only the keys written in one mapping (and in each mapping merged) must differ."""

    def construct_document(self, node):
        _check_expansion(node)
        self._unique_keys_checked = set()
        return super().construct_document(node)

    def construct_mapping(self, node, deep=False):
        self._check_unique_keys(node)
        return super().construct_mapping(node, deep=deep)

    def construct_object(self, node, deep=False):
        """A value YAML's grammar allows but Python cannot build (``2024-13-45``, an integer of 5000 digits,
        ``!!float abc``) is one line naming its place, not a ``ValueError`` traceback."""
        try:
            return super().construct_object(node, deep=deep)
        except ValueError as exc:
            raise _Refused(_unreadable(node, exc)) from None

    def _check_unique_keys(self, node) -> None:
        """``node``'s own keys, then those of the mappings it merges, before the merge flattens them in (each
        mapping once: an anchored mapping is checked where it is first built or merged)."""
        import yaml

        checked = self.__dict__.setdefault("_unique_keys_checked", set())
        if not isinstance(node, yaml.MappingNode) or id(node) in checked:
            return
        checked.add(id(node))
        first = {}
        for key_node, value_node in node.value:
            if key_node.tag == _MERGE_TAG:
                key = _MERGE_TAG  # a second `<<:` would replace the first
                for merged in value_node.value if isinstance(value_node, yaml.SequenceNode) else [value_node]:
                    self._check_unique_keys(merged)
            elif not isinstance(key_node, yaml.ScalarNode):
                continue  # a list or a mapping as a key: PyYAML refuses it itself (unhashable)
            elif key_node.tag == _VALUE_TAG:
                key = key_node.value  # `=`, which PyYAML reads as the text "="
            else:
                key = self.construct_object(key_node)
            try:
                earlier = first.setdefault(key, key_node)
            except TypeError:  # unhashable: PyYAML's own message
                continue
            if earlier is not key_node:
                name = "'<<'" if key == _MERGE_TAG else _shown(key)
                raise _Refused(f"duplicate key {name} at {_place(key_node)} (first at {_place(earlier)}): "
                               "give each key once (YAML would keep only the last value)")


def _unreadable(node, exc: ValueError) -> str:
    """The line for a scalar that matched a YAML type but whose value could not be built."""
    kind = node.tag.rsplit(":", 1)[-1]
    if kind == "int" and len(str(node.value)) > 1000:  # Python reads at most 4300 digits (sys.int_info)
        return (f"the integer at {_place(node)} has {len(node.value)} digits, more than can be read: write it as a "
                "float (1.5e300) or check it")
    reason = (str(exc).splitlines() or [type(exc).__name__])[0][:200]
    what = {"timestamp": "date", "int": "integer", "float": "number"}.get(kind, "value")
    return (f"the {what} {_shown(node.value)} at {_place(node)} cannot be read ({reason}): correct it, or quote it "
            "to keep it as text")


def _place(node) -> str:
    mark = node.start_mark
    return f"line {mark.line + 1}, column {mark.column + 1}"


def _shown(value) -> str:
    from trajgen.io.validation import shown

    return shown(value)


@functools.cache
def _loaders():
    """The checked safe loaders (:class:`_Checks`), libyaml's first when PyYAML has it, each also reading
    :data:`EXPONENT_FLOAT` as a float."""
    import yaml

    bases = [b for b in (getattr(yaml, "CSafeLoader", None), yaml.SafeLoader) if b is not None]
    loaders = []
    for base in bases:
        loader = type(f"Checked{base.__name__}", (_Checks, base), {})
        loader.add_implicit_resolver("tag:yaml.org,2002:float", EXPONENT_FLOAT, list("-+0123456789."))
        loaders.append(loader)
    return loaders


def yaml_document(text: str, source: str):
    """The document YAML ``text`` holds; a syntax error is one :class:`~trajgen.errors.InputError` line,
    ``source`` and the line, column and problem.

    Numbers may be written with an exponent alone (``time: 1.7e9``, ``5e-1``), as YAML 1.2 and every other
    reader of numbers take them. Parsed by libyaml when PyYAML has it (its wheels do: four times faster on a
    waypoint file of 10⁴ poses), else by PyYAML's own safe loader; both build the same documents. A syntax
    error is read again by PyYAML's loader, whose account of it is the more telling ("but got '-'").

    Refused as well, each with one line: a key given twice in one mapping (which YAML resolves silently to the
    last value), and a document that expands beyond ``MAX_YAML_VALUES`` values (aliases counted in full)
    or nests deeper than ``MAX_YAML_DEPTH`` levels, before anything is built from it. Anchors, aliases and
    merge keys (``<<: *defaults``) within those bounds read as YAML defines them."""
    import yaml

    *fast, python = _loaders()
    first_error = None
    try:
        for loader in fast:
            try:
                return yaml.load(text, Loader=loader)
            except yaml.YAMLError as exc:
                first_error = first_error or exc
        try:
            return yaml.load(text, Loader=python)  # the same document if only libyaml refused it
        except RecursionError:  # PyYAML's composer recurses: nesting libyaml had refused, or would have
            if first_error is None:
                raise _Refused(f"the YAML nests too deeply to be read (more than the {MAX_YAML_DEPTH} levels a "
                               "trajgen file may have): flatten the lists and mappings inside one another") from None
            raise first_error from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise InputError(f"{source}: malformed YAML{where}: {problem}") from None
    except _Refused as exc:
        raise InputError(f"{source}: {exc}") from None

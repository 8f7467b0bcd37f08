"""The firmware's own constants, as the Python side needs them, read from the firmware's sources.

The host client must name the strategies and estimators LOC takes, count its check frames and bound
VERIFY; the bench must size the matrix bitmap and the air's packets. None of these is copied by hand:
each is read from the C file that defines it — a ``#define`` of an integer expression, an enum
member, or a table of PROGMEM names indexed by an enum — so a change on the C side is what the Python
side sees, and a constant that moved or changed form is an error naming the file and the name.

`define` reads only what C states plainly: integer literals (``2u``, ``0x20``), other object-like
macros of the same file, ``+ - * / % << >> ( )`` and casts to an integer type; anything else is
refused. `evaluated` hands a header's macros to the host C compiler for what only C can work out
(the worst-case frame counts, whose ``ceil(log2 n)`` is a chain of conditionals), with the board's
values for the macros the header takes from elsewhere.
"""

from __future__ import annotations

import ast
import functools
import os
import re
import subprocess
import tempfile
from pathlib import Path

from ledloc.paths import REPO_ROOT


class FirmwareFactError(LookupError):
    """A constant the Python side needs is missing from its firmware file or is not plain C."""


_DEFINE = re.compile(r"^[ \t]*#[ \t]*define[ \t]+(\w+)(?!\()[ \t]+(.*?)[ \t]*(?:/\*.*?\*/)?[ \t]*$", re.M)
_INT_LITERAL = re.compile(r"\b(0[xX][0-9a-fA-F]+|\d+)[uUlL]*\b")
_CAST = re.compile(r"\(\s*(?:unsigned|signed|int|long|short|char|u?int(?:8|16|32|64)_t|size_t)"
                   r"(?:\s+(?:int|long|short|char))*\s*\)")
_OPERATORS = (ast.Add, ast.Sub, ast.Mult, ast.FloorDiv, ast.Mod, ast.LShift, ast.RShift)


def source(relative: str) -> str:
    """The text of a firmware or emulator source file, by its path in the repository."""
    path = REPO_ROOT / relative
    try:
        return path.read_text()
    except OSError as exc:
        raise FirmwareFactError(f"{path}: cannot read it ({exc.strerror}); the firmware's constants come "
                                "from the repository's sources (a clone, or LEDLOC_REPO)") from None


def _strip_comments(text: str) -> str:
    return re.sub(r"/\*.*?\*/|//[^\n]*", " ", text, flags=re.S)


@functools.cache
def _defines(relative: str) -> dict[str, str]:
    text = re.sub(r"\\\n", " ", source(relative))
    return {name: _strip_comments(body).strip() for name, body in _DEFINE.findall(text)}


def _evaluate(relative: str, name: str, expr: str, seen: frozenset[str]) -> int:
    macros = _defines(relative)
    text = _CAST.sub(" ", expr)
    text = _INT_LITERAL.sub(lambda m: str(int(m.group(1), 0)), text).replace("/", "//")
    try:
        tree = ast.parse(text, mode="eval")
    except SyntaxError:
        raise FirmwareFactError(f"{relative}: {name} is not a plain integer expression: {expr!r}") from None

    def value(node: ast.AST) -> int:
        if isinstance(node, ast.Expression):
            return value(node.body)
        if isinstance(node, ast.Constant) and isinstance(node.value, int):
            return node.value
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
            return -value(node.operand) if isinstance(node.op, ast.USub) else value(node.operand)
        if isinstance(node, ast.BinOp) and isinstance(node.op, _OPERATORS):
            left, right = value(node.left), value(node.right)
            return {ast.Add: left + right, ast.Sub: left - right, ast.Mult: left * right,
                    ast.FloorDiv: left // right if right else 0, ast.Mod: left % right if right else 0,
                    ast.LShift: left << right, ast.RShift: left >> right}[type(node.op)]
        if isinstance(node, ast.Name) and node.id in macros and node.id not in seen:
            return _evaluate(relative, node.id, macros[node.id], seen | {node.id})
        raise FirmwareFactError(f"{relative}: {name} = {expr!r} uses what this reader does not evaluate "
                                f"({ast.unparse(node)})")

    return value(tree)


def define_text(relative: str, name: str) -> str:
    """The body of ``#define name <body>`` (comments dropped), for a macro that names something."""
    try:
        return _defines(relative)[name]
    except KeyError:
        raise FirmwareFactError(f"{relative}: no #define {name}") from None


def define(relative: str, name: str) -> int:
    """The value of ``#define name <integer expression>`` in a firmware or emulator source file."""
    try:
        expr = _defines(relative)[name]
    except KeyError:
        raise FirmwareFactError(f"{relative}: no #define {name}") from None
    return _evaluate(relative, name, expr, frozenset({name}))


@functools.cache
def enum_members(relative: str, last: str) -> dict[str, int]:
    """The members of the enum that ends with (or contains) ``last``, with their values."""
    text = _strip_comments(source(relative))
    for body in re.findall(r"\benum\b[^{;]*\{(.*?)\}", text, flags=re.S):
        members: dict[str, int] = {}
        following = 0
        for item in (i.strip() for i in body.split(",")):
            if not item:
                continue
            member, _, expr = (part.strip() for part in item.partition("="))
            if expr:
                following = members[expr] if expr in members else int(_INT_LITERAL.sub(
                    lambda m: str(int(m.group(1), 0)), expr))
            members[member] = following
            following += 1
        if last in members:
            return members
    raise FirmwareFactError(f"{relative}: no enum with a member {last}")


def enum_value(relative: str, member: str) -> int:
    return enum_members(relative, member)[member]


@functools.cache
def name_table(relative: str, table: str, enum_file: str) -> tuple[str, ...]:
    """A PROGMEM table of names, ``static const char *const table[] PROGMEM = {[ENUM] = name, ...}``,
    in the enum's order: each entry's string from its ``static const char name[] PROGMEM = "..."``."""
    text = _strip_comments(source(relative))
    strings = dict(re.findall(r"\bstatic\s+const\s+char\s+(\w+)\s*\[\s*\]\s*PROGMEM\s*=\s*\"([^\"]*)\"",
                              text))
    match = re.search(rf"\b{re.escape(table)}\s*\[[^\]]*\]\s*PROGMEM\s*=\s*\{{(.*?)\}}", text, flags=re.S)
    if not match:
        raise FirmwareFactError(f"{relative}: no PROGMEM table {table}")
    entries = re.findall(r"\[\s*(\w+)\s*\]\s*=\s*(\w+)", match.group(1))
    if not entries:
        raise FirmwareFactError(f"{relative}: {table} is not a table of [ENUM] = name entries")
    index = enum_members(enum_file, entries[0][0])
    named: dict[int, str] = {}
    for member, var in entries:
        if var not in strings:
            raise FirmwareFactError(f"{relative}: {table}[{member}] names {var}, not a PROGMEM string here")
        named[index[member]] = strings[var]
    if sorted(named) != list(range(len(named))):
        raise FirmwareFactError(f"{relative}: {table} leaves gaps in {enum_file}'s enum")
    return tuple(named[i] for i in range(len(named)))


_MACRO = re.compile(r"^[ \t]*#[ \t]*define[ \t]+\w+.*$", re.M)


@functools.cache
def evaluated(relative: str, names: tuple[str, ...], given: tuple[tuple[str, int], ...]) -> dict[str, int]:
    """The integer values of macros of a firmware header, worked out by the host C compiler from the
    header's own #define lines, `given` (name, value) standing for the macros it takes from elsewhere
    (e.g. FRAME_ROWS from the board). A macro the header does not define, or one that does not come
    out an integer constant, is an error naming it."""
    text = re.sub(r"\\\n", " ", source(relative))
    defines = "\n".join(line for line in _MACRO.findall(text) if not re.search(r"_H\s*$", line))
    lines = [f"#define {name} ({value})" for name, value in given] + [defines, "#include <stdio.h>",
             "int main(void) {"]
    lines += [f'    printf("%s %lld\\n", "{n}", (long long)({n}));' for n in names] + ["    return 0;", "}"]
    compiler = os.environ.get("CC", "cc")
    with tempfile.TemporaryDirectory(prefix="ledloc-facts-") as tmp:
        c_file, exe = Path(tmp) / "facts.c", Path(tmp) / "facts"
        c_file.write_text("\n".join(lines) + "\n")
        try:
            built = subprocess.run([compiler, "-w", "-o", str(exe), str(c_file)], capture_output=True,
                                   text=True, timeout=60)
        except OSError as exc:
            raise FirmwareFactError(f"{relative}: cannot run the host C compiler {compiler!r} "
                                    f"({exc})") from None
        if built.returncode != 0:
            raise FirmwareFactError(f"{relative}: {', '.join(names)} do not evaluate with "
                                    f"{dict(given)}: {built.stderr.strip().splitlines()[:3]}")
        out = subprocess.run([str(exe)], capture_output=True, text=True, timeout=60, check=True).stdout
    return {name: int(value) for name, value in (line.split() for line in out.splitlines())}

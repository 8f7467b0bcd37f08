"""Directives that document what autodoc cannot see: the pytest plugin's options, fixtures and
markers, and the ``ledloc`` command's subcommands, each generated from the code that defines it (the
plugin's ``pytest_addoption``, its fixture functions, ``MARKERS``; the CLI's argparse parser), so the
reference cannot drift from it.

Object types ``fixture`` and ``marker`` are added to the standard domain, so each fixture and marker
is an entry of the inventory (objects.inv) and can be referred to as :fixture:`bench`.
"""

from __future__ import annotations

import os
import textwrap

import pytest
from docutils import nodes
from docutils.statemachine import StringList
from sphinx.application import Sphinx
from sphinx.util.docutils import SphinxDirective


class PluginIntrospectionError(RuntimeError):
    """pytest no longer exposes what the reference is generated from."""


def _nested(directive: SphinxDirective, lines: list[str]) -> list[nodes.Node]:
    node = nodes.section()
    node.document = directive.state.document
    directive.state.nested_parse(StringList(lines, source=directive.get_source_info()[0]),
                                 directive.content_offset, node)
    return node.children


def _indented(text: str) -> list[str]:
    return ["   " + line if line else "" for line in textwrap.dedent(text).strip("\n").splitlines()]


def _docstring(obj: object) -> str:
    doc = obj.__doc__ or ""
    first, _, rest = doc.partition("\n")
    return first.strip() + ("\n" + textwrap.dedent(rest) if rest else "")


class PytestOptions(SphinxDirective):
    """The plugin's command-line options and ini keys, as pytest_addoption registers them."""

    def run(self) -> list[nodes.Node]:
        from ledloc.testing import plugin

        parser = pytest.Parser(_ispytest=True)
        plugin.pytest_addoption(parser)
        lines = [".. program:: pytest", ""]
        for group in parser._groups:  # noqa: SLF001 - pytest keeps the registered options there
            for option in group.options:
                names = ", ".join(option.names())
                attrs = option.attrs()  # the argparse action's attributes
                flag = option.names()[-1].lstrip("-")
                metavar = attrs.get("metavar") or flag.upper().replace("-", "_")
                metavar = "" if attrs.get("nargs") == 0 else metavar  # a flag (store_true) takes none
                lines += [f".. option:: {names}{'=' + metavar if metavar else ''}", "",
                          *_indented(attrs.get("help") or ""), ""]
        lines += ["ini keys (``[pytest]`` or ``[tool.pytest.ini_options]``), each below the command line "
                  "and the environment: " + ", ".join(f"``{name}``" for name in sorted(parser._inidict)), ""]
        return _nested(self, lines)


class PytestFixtures(SphinxDirective):
    """Each fixture the plugin defines: its name, scope and docstring."""

    def run(self) -> list[nodes.Node]:
        from ledloc.testing import plugin

        lines: list[str] = []
        for name, obj in vars(plugin).items():
            marker = getattr(obj, "_fixture_function_marker", None)
            if marker is None:
                continue
            if not obj.__doc__:
                raise PluginIntrospectionError(f"the plugin's fixture {name!r} has no docstring to document")
            scope = marker.scope if isinstance(marker.scope, str) else "dynamic"
            scope += ", autouse: every test has it" if marker.autouse else ""
            lines += [f".. fixture:: {marker.name or name}", "", f"   *scope: {scope}*", "",
                      *_indented(_docstring(obj)), ""]
        if not lines:
            raise PluginIntrospectionError("no fixture found in ledloc.testing.plugin: has pytest changed "
                                           "how a fixture function is marked?")
        return _nested(self, lines)


class PytestMarkers(SphinxDirective):
    """The markers the plugin registers (ledloc.testing.plugin.MARKERS)."""

    def run(self) -> list[nodes.Node]:
        from ledloc.testing import plugin

        lines: list[str] = []
        for name, text in plugin.MARKERS.items():
            lines += [f".. marker:: {name}", "", *_indented(text), ""]
        return _nested(self, lines)


class Commands(SphinxDirective):
    """Each ``ledloc`` subcommand's ``--help``, from the CLI's own parser."""

    def run(self) -> list[nodes.Node]:
        from ledloc.commands import cli

        previous = os.environ.get("COLUMNS")
        os.environ["COLUMNS"] = "100"  # argparse wraps the help to the terminal's width
        try:
            parser = cli._parser()  # noqa: SLF001 - the one parser `ledloc` runs
            subparsers = next(a for a in parser._actions if a.choices and a.dest == "command")  # noqa: SLF001
            out: list[nodes.Node] = []
            for name, sub in subparsers.choices.items():
                section = nodes.section(ids=[f"command-{name}"], names=[f"ledloc {name}"])
                section += nodes.title(text=f"ledloc {name}")
                section += nodes.literal_block(text=sub.format_help(), language="text")
                out.append(section)
            return out
        finally:
            if previous is None:
                del os.environ["COLUMNS"]
            else:
                os.environ["COLUMNS"] = previous


def setup(app: Sphinx) -> dict[str, object]:
    app.add_object_type("fixture", "fixture", "pair: %s; pytest fixture")
    app.add_object_type("marker", "marker", "pair: %s; pytest marker")
    app.add_directive("ledloc-pytest-options", PytestOptions)
    app.add_directive("ledloc-pytest-fixtures", PytestFixtures)
    app.add_directive("ledloc-pytest-markers", PytestMarkers)
    app.add_directive("ledloc-commands", Commands)
    return {"parallel_read_safe": True}

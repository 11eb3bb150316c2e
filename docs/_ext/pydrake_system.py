"""Sphinx directive ``.. pydrake_system::``: a system's port block drawn as
Drake's manual draws it, a box with the system's name, its input ports on
the left (arrows in) and its output ports on the right (arrows out).

The directive's content is the YAML of the docstring block::

    .. pydrake_system::

        name: SensorCapsules
        input_ports:
        - state
        - arm_state (optional)
        output_ports:
        - status

HTML gets a small table (styled by ``_static/pydrake_system.css``); other
builders get a literal block of the same text.
"""

from __future__ import annotations

import html

import yaml
from docutils import nodes
from docutils.parsers.rst import Directive


def _ports(data, key: str) -> list[str]:
    ports = data.get(key) or []
    if not isinstance(ports, list):
        raise ValueError(f"{key} must be a list of port names")
    return [str(p) for p in ports]


def system_html(data: dict) -> str:
    """The HTML block of one system: inputs | name | outputs."""
    name = html.escape(str(data["name"]))

    def column(ports, side):
        rows = "".join(
            f'<div class="pds-port pds-{side}">'
            + (f"{html.escape(p)} &rarr;" if side == "in" else
               f"&rarr; {html.escape(p)}") + "</div>" for p in ports)
        return f'<div class="pds-ports pds-{side}s">{rows}</div>'

    return ('<div class="pydrake-system">'
            + column(_ports(data, "input_ports"), "in")
            + f'<div class="pds-box">{name}</div>'
            + column(_ports(data, "output_ports"), "out") + "</div>")


class PydrakeSystemDirective(Directive):
    has_content = True

    def run(self):
        text = "\n".join(self.content)
        try:
            data = yaml.safe_load(text)
            if not isinstance(data, dict) or "name" not in data:
                raise ValueError("needs a mapping with a 'name'")
            block = system_html(data)
        except (yaml.YAMLError, ValueError) as e:
            raise self.error(f"pydrake_system: {e}")
        return [nodes.raw("", block, format="html"),
                nodes.literal_block(text, text, classes=["pds-text"])]


def _skip_text_in_html(app, doctree, docname):
    if app.builder.format == "html":
        for node in list(doctree.findall(nodes.literal_block)):
            if "pds-text" in node.get("classes", []):
                node.parent.remove(node)


def setup(app):
    app.add_directive("pydrake_system", PydrakeSystemDirective)
    app.add_css_file("pydrake_system.css")
    app.connect("doctree-resolved", _skip_text_in_html)
    return {"parallel_read_safe": True, "parallel_write_safe": True}

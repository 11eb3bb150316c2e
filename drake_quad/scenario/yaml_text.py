"""Reading YAML text: PyYAML's safe loader with YAML 1.2's numbers."""

from __future__ import annotations

import re

import yaml


class YamlLoader(yaml.SafeLoader):
    """PyYAML's safe loader with YAML 1.2's numbers: ``1.0e9`` and ``1e-3``
    are floats (YAML 1.1, PyYAML's default, reads an exponent without a
    sign or without a dot as a string)."""


YamlLoader.yaml_implicit_resolvers = {
    k: [(tag, regexp) for tag, regexp in v
        if tag != "tag:yaml.org,2002:float"]
    for k, v in yaml.SafeLoader.yaml_implicit_resolvers.items()}
YamlLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
                  |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
                  |[-+]?\.[0-9_]+(?:[eE][-+]?[0-9]+)?
                  |[-+]?\.(?:inf|Inf|INF)
                  |\.(?:nan|NaN|NAN))$""", re.X),
    list("-+0123456789."))


def yaml_load(text: str):
    """Parses YAML text with :class:`YamlLoader` (safe, YAML 1.2 floats)."""
    return yaml.load(text, Loader=YamlLoader)


__all__ = ["YamlLoader", "yaml_load"]

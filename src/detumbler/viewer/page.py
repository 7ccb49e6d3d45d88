"""Record meshcat commands in-process and write them as one self-contained page.

meshcat's own ``static_html()`` asks its server for the scene; the recorder
below keeps the same scene tree (meshcat's :mod:`meshcat.servers.tree`) without
a server, so a page can be written with no process or port. The page inlines
meshcat's ``main.min.js`` and the msgpack commands, replays the commands
synchronously (so the animation finds its objects), and understands one URL
option: ``page.html#t=12.5`` pauses the animation at 12.5 s of page time, which
is how screenshots at chosen times are taken.

This module imports meshcat; only :mod:`detumbler.viewer.viewer` imports it.
"""

from __future__ import annotations

import base64
import json
from importlib import resources
from typing import Any

import umsgpack
from meshcat.servers.tree import SceneTree, find_node, walk

from detumbler.errors import InvalidInputError

COMMANDS_ELEMENT_ID = "detumbler-commands"
"""``id`` of the page's ``<script type="application/json">`` holding the commands."""

_TEMPLATE = """<!DOCTYPE html>
<html>
<head>
<meta charset="utf-8">
<meta name="generator" content="detumbler {version}">
<title>{title}</title>
<style>
body {{ margin: 0; }}
#meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}
</style>
</head>
<body>
<div id="meshcat-pane"></div>
<script>
{main_js}
</script>
<script type="application/json" id="{commands_id}">
{commands}
</script>
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
(function () {{
  var commands = JSON.parse(document.getElementById("{commands_id}").textContent);
  for (var i = 0; i < commands.length; i++) {{
    var raw = atob(commands[i]);
    var bytes = new Uint8Array(raw.length);
    for (var j = 0; j < raw.length; j++) {{ bytes[j] = raw.charCodeAt(j); }}
    viewer.handle_command_bytearray(bytes);
  }}
  // "#t=<seconds>" (or "?t=<seconds>") holds the animation at that page time.
  var match = /[#?&]t=([0-9.eE+-]+)/.exec(window.location.hash + window.location.search);
  if (match !== null && viewer.animator.actions.length > 0) {{
    var t = parseFloat(match[1]);
    viewer.animator.pause();
    viewer.animator.seek(t);
    viewer.animator.display_progress(t);
  }}
}})();
</script>
</body>
</html>
"""


def _lower(command: Any) -> dict[str, Any]:
    lowered: dict[str, Any] = command.lower()
    return lowered


class SceneRecorder:
    """A meshcat window that keeps the scene instead of sending it to a server.

    It implements the part of ``meshcat.visualizer.ViewerWindow`` that
    ``meshcat.Visualizer`` uses (``send``, ``get_scene``), so
    ``meshcat.Visualizer(window=SceneRecorder())`` draws into it. Like
    meshcat's server it keeps one object, transform, property list and
    animation per path, so later commands replace earlier ones.

    Args:
        forward: another window (a live ``ViewerWindow``) that receives every
            command too; ``None`` for none.
    """

    def __init__(self, forward: Any = None) -> None:
        self.forward = forward
        self._tree: Any = SceneTree()

    def send(self, command: Any) -> None:
        """Record one meshcat command (``SetObject``, ``SetTransform``, ...)."""
        data = _lower(command)
        packed = umsgpack.packb(data)
        path = [p for p in str(data.get("path", "")).split("/") if p]
        node = find_node(self._tree, path)
        kind = data["type"]
        if kind == "set_object":
            node.object = packed
            node.properties = []
        elif kind == "set_transform":
            node.transform = packed
        elif kind == "set_property":
            node.properties.append(packed)
        elif kind == "set_animation":
            node.animation = packed
        elif kind == "delete":
            if path:
                parent = find_node(self._tree, path[:-1])
                parent.pop(path[-1], None)
            else:
                self._tree = SceneTree()
        if self.forward is not None:
            self.forward.send(command)

    def commands(self) -> list[bytes]:
        """The scene as msgpack commands, in the order a browser must apply them.

        Objects, properties and transforms come parent first; animations come
        last, because an animation needs its target objects to exist.
        """
        drawing: list[bytes] = []
        animations: list[bytes] = []
        for node in walk(self._tree):
            if node.object is not None:
                drawing.append(node.object)
            drawing.extend(node.properties)
            if node.transform is not None:
                drawing.append(node.transform)
            if node.animation is not None:
                animations.append(node.animation)
        return drawing + animations

    def get_scene(self) -> str:
        """The self-contained page (what ``Visualizer.static_html()`` returns)."""
        return page_html(self.commands())


def _main_js() -> str:
    return (resources.files("meshcat") / "viewer" / "dist" / "main.min.js").read_text("utf-8")


def page_html(commands: list[bytes], title: str = "detumbler") -> str:
    """One HTML page that replays ``commands`` with meshcat's inlined viewer.

    Args:
        commands: msgpack-encoded meshcat commands, applied in order.
        title: the page title.

    Returns:
        The page as text; it references no external file or URL.
    """
    encoded = [base64.b64encode(c).decode("ascii") for c in commands]
    # One command per line keeps the page diffable; "</" cannot occur in base64.
    body = "[\n" + ",\n".join(json.dumps(e) for e in encoded) + "\n]"
    from detumbler import __version__

    # The generator tag (detumbler.output.PAGE_SIGNATURE) lets a later run
    # replace this page, and nothing else, at the same path.
    return _TEMPLATE.format(
        title=title,
        version=__version__,
        main_js=_main_js(),
        commands_id=COMMANDS_ELEMENT_ID,
        commands=body,
    )


def read_page_commands(html: str) -> list[dict[str, Any]]:
    """Decode the commands embedded in a page written by :func:`page_html`.

    Args:
        html: the page text.

    Returns:
        The commands as dicts (``{"type": "set_object", "path": ..., ...}``).

    Raises:
        ValueError: the page holds no command block.
    """
    start_tag = f'<script type="application/json" id="{COMMANDS_ELEMENT_ID}">'
    start = html.find(start_tag)
    if start < 0:
        raise InvalidInputError(
            f"no {COMMANDS_ELEMENT_ID!r} block in the page: not a page written by detumbler"
        )
    end = html.index("</script>", start)
    encoded = json.loads(html[start + len(start_tag) : end])
    return [umsgpack.unpackb(base64.b64decode(e)) for e in encoded]

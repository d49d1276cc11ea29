"""A stand-in for meshcat's server window that records the scene and writes static HTML.

``meshcat.Visualizer(window=SceneRecorder())`` accepts every command a live
viewer accepts (pinocchio's ``MeshcatVisualizer`` included) and keeps the scene
tree the way meshcat's ZeroMQ server does (per path: the object, its
properties, its transform; one animation). No server process, no port.

:func:`scene_html` turns the recording into one HTML file: meshcat's viewer
bundle (three.js included) inline, the commands msgpack-encoded and gzipped
inline (decompressed by the browser's ``DecompressionStream``), the meshes
inside the commands. A browser opens it from ``file://`` with no network.
Append ``#t=SECONDS`` to the URL to pause the animation at that time.
"""

from __future__ import annotations

import base64
import gzip
import html
import struct
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import umsgpack

_ANIMATION = "<animation>"


@dataclass
class _Node:
    object: dict[str, Any] | None = None
    properties: list[dict[str, Any]] = field(default_factory=list)
    transform: dict[str, Any] | None = None


class SceneRecorder:
    """Records meshcat commands (``send``) into a scene tree.

    Attributes:
        nodes: path -> recorded node, in the order paths first appeared.
        animation: the last ``set_animation`` command, lowered, or None.
    """

    def __init__(self) -> None:
        """Start with an empty scene."""
        self.nodes: dict[str, _Node] = {}
        self.animation: dict[str, Any] | None = None

    # meshcat.Visualizer calls window.send(command) with an object that has .lower()
    def send(self, command: Any) -> None:
        """Apply one meshcat command (an object with ``lower()``)."""
        data = command.lower()
        kind = data["type"]
        path = "/" + "/".join(p for p in str(data.get("path", "")).split("/") if p)
        if kind == "set_animation":
            self.animation = data
            return
        if kind == "delete":
            if path == "/":
                self.nodes.clear()
                self.animation = None
            else:
                for p in [p for p in self.nodes if p == path or p.startswith(path + "/")]:
                    del self.nodes[p]
            return
        node = self.nodes.setdefault(path, _Node())
        if kind == "set_object":
            node.object = data
            node.properties = []
        elif kind == "set_transform":
            node.transform = data
        elif kind == "set_property":
            node.properties.append(data)
        # capture_image and other commands have no scene state

    def get_image(self) -> None:
        """Not available without a browser."""
        raise NotImplementedError("a recorded scene has no browser to capture an image from")

    # ----------------------------------------------------------------- queries
    def object_paths(self) -> list[str]:
        """Paths that carry an object (geometry), in scene order."""
        return [p for p, n in self.nodes.items() if n.object is not None]

    def object(self, path: str) -> dict[str, Any] | None:
        """The lowered ``set_object`` command at ``path``, or None."""
        node = self.nodes.get(path)
        return None if node is None else node.object

    def animated_paths(self) -> list[str]:
        """Paths the animation moves."""
        if self.animation is None:
            return []
        return [str(a["path"]) for a in self.animation["animations"]]

    def commands(self) -> list[dict[str, Any]]:
        """The commands that rebuild the scene: objects, properties, transforms, then the animation."""
        out: list[dict[str, Any]] = []
        for node in self.nodes.values():
            if node.object is not None:
                out.append(node.object)
            out.extend(node.properties)
            if node.transform is not None:
                out.append(node.transform)
        if self.animation is not None:
            out.append(self.animation)
        return out


def _viewer_bundle() -> str:
    import meshcat

    js = Path(meshcat.__file__).parent / "viewer" / "dist" / "main.min.js"
    text = js.read_text(encoding="utf-8")
    return text.replace("</script", "<\\/script")


def pack_commands(commands: list[dict[str, Any]], compress: bool = True) -> bytes:
    """Length-prefixed msgpack commands (floats in single precision), gzipped if ``compress``."""
    parts = []
    for c in commands:
        m = umsgpack.packb(c, force_float_precision="single")
        parts.append(struct.pack("<I", len(m)) + m)
    payload = b"".join(parts)
    return gzip.compress(payload, compresslevel=6, mtime=0) if compress else payload


def unpack_commands(blob: bytes, compressed: bool = True) -> list[dict[str, Any]]:
    """Inverse of :func:`pack_commands` (for tests and inspection)."""
    payload = gzip.decompress(blob) if compressed else blob
    out, off = [], 0
    while off < len(payload):
        (n,) = struct.unpack_from("<I", payload, off)
        off += 4
        out.append(umsgpack.unpackb(payload[off : off + n]))
        off += n
    return out


_LOADER = r"""
(function () {
  var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
  window.viewer = viewer;
  function fail(e) {
    var d = document.getElementById("vfc-status");
    d.style.display = "block";
    d.textContent = "vfc_pin: could not load the scene: " + e;
    document.body.setAttribute("data-vfc-state", "error");
  }
  function run(buf) {
    var dv = new DataView(buf.buffer, buf.byteOffset, buf.byteLength), off = 0;
    while (off < buf.length) {
      var n = dv.getUint32(off, true);
      off += 4;
      viewer.handle_command_bytearray(buf.slice(off, off + n));
      off += n;
    }
  }
  // #t=SECONDS pauses the animation at that time (deterministic screenshots, links to a moment).
  function seekFromHash() {
    var m = /(?:^#|[#&])t=([0-9.eE+-]+)/.exec(location.hash);
    if (!m) return;
    var t = parseFloat(m[1]), a = viewer.animator;
    a.play();
    a.pause();
    a.seek(t);
    a.display_progress(t);
  }
  window.vfcSeek = function (t) { location.hash = "t=" + t; seekFromHash(); };
  var s = atob(document.getElementById("vfc-scene").textContent.trim());
  var data = new Uint8Array(s.length);
  for (var i = 0; i < s.length; i++) data[i] = s.charCodeAt(i);
  var ready = COMPRESSED
    ? new Response(new Blob([data]).stream().pipeThrough(new DecompressionStream("gzip")))
        .arrayBuffer().then(function (b) { return new Uint8Array(b); })
    : Promise.resolve(data);
  ready.then(run).then(function () {
    seekFromHash();
    window.addEventListener("hashchange", seekFromHash);
    document.body.setAttribute("data-vfc-state", "ready");
  }).catch(fail);
})();
"""


def scene_html(recorder: SceneRecorder, title: str = "vfc_pin", compress: bool = True) -> str:
    """One self-contained HTML document that shows (and plays) the recorded scene."""
    blob = base64.b64encode(pack_commands(recorder.commands(), compress)).decode("ascii")
    loader = _LOADER.replace("COMPRESSED", "true" if compress else "false")
    return f"""<!DOCTYPE html>
<html>
<head>
<meta charset="utf-8">
<title>{html.escape(title)}</title>
<style>
body {{ margin: 0; }}
#meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}
#vfc-status {{ display: none; position: absolute; left: 1em; top: 1em; color: #b00; font: 14px sans-serif; }}
</style>
</head>
<body data-vfc-state="loading">
<div id="meshcat-pane"></div>
<div id="vfc-status"></div>
<script type="application/octet-stream" id="vfc-scene">
{blob}
</script>
<script>
{_viewer_bundle()}
</script>
<script>
{loader}
</script>
</body>
</html>
"""


def srcdoc_iframe(document: str, height: int = 420) -> str:
    """An ``<iframe srcdoc=...>`` holding ``document`` (for notebooks)."""
    srcdoc = document.replace("&", "&amp;").replace('"', "&quot;")
    return (
        f'<div style="height: {int(height)}px; width: 100%; overflow: hidden; resize: both">'
        f'<iframe srcdoc="{srcdoc}" style="width: 100%; height: 100%; border: none"></iframe></div>'
    )

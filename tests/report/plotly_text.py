"""Text that fits in report pages, checked in headless Chromium: in every plotly figure, no two
SVG text boxes overlap and all lie inside the figure, and every 3-D scene leaves a blank edge
inside its viewport (a scene that touches the edge is cut there).

The 3-D scenes' own axis labels and tick labels are drawn by WebGL, not as SVG text, so the
blank-edge check on the rendered pixels (``Plotly.toImage``) is what guards them.
"""

from __future__ import annotations

import html
import json
import re
from pathlib import Path

TOUCH_PX = 1.0
"""Boxes may touch: an overlap of up to this many CSS pixels either way is allowed."""
EDGE_PX = 3
"""Width of the strip inside a scene's viewport that must stay blank (CSS pixels)."""

_COLLECT = """
<script>
window.addEventListener("load", function () {
  setTimeout(function () {
    var plots = Array.from(document.querySelectorAll(".js-plotly-plot"));
    Promise.all(plots.map(function (gd, index) {
      var r = gd.getBoundingClientRect();
      var texts = [];
      gd.querySelectorAll("svg text").forEach(function (t) {
        var b = t.getBoundingClientRect();
        if (!t.textContent.trim() || b.width === 0 || b.height === 0) return;
        if (!t.checkVisibility({opacityProperty: true, visibilityProperty: true})) return;
        texts.push({text: t.textContent, box: [b.left, b.top, b.right, b.bottom]});
      });
      var full = gd._fullLayout;
      var title = (full.title && full.title.text) || ("plot " + index);
      var record = {title: title, box: [r.left, r.top, r.right, r.bottom], texts: texts,
                    scenes: []};
      var scenes = (full._subplots && full._subplots.gl3d) || [];
      if (!scenes.length) return record;
      return Plotly.toImage(gd, {format: "png", width: full.width, height: full.height})
        .then(function (url) {
          return new Promise(function (done) {
            var img = new Image();
            img.onload = function () {
              var c = document.createElement("canvas");
              c.width = img.width; c.height = img.height;
              var ctx = c.getContext("2d");
              ctx.drawImage(img, 0, 0);
              var s = full._size;
              scenes.forEach(function (id) {
                var d = full[id].domain;
                var x0 = Math.ceil(s.l + d.x[0] * s.w), x1 = Math.floor(s.l + d.x[1] * s.w);
                var y0 = Math.ceil(s.t + (1 - d.y[1]) * s.h);
                var y1 = Math.floor(s.t + (1 - d.y[0]) * s.h);
                var inked = {};
                var e = EDGE_PX;
                var strips = {top: [x0, y0, x1 - x0, e], bottom: [x0, y1 - e, x1 - x0, e],
                              left: [x0, y0, e, y1 - y0], right: [x1 - e, y0, e, y1 - y0]};
                Object.keys(strips).forEach(function (side) {
                  var a = strips[side], px = ctx.getImageData(a[0], a[1], a[2], a[3]).data, n = 0;
                  for (var k = 0; k < px.length; k += 4) {
                    if (px[k + 3] > 0 && (px[k] < 245 || px[k + 1] < 245 || px[k + 2] < 245)) n++;
                  }
                  inked[side] = n;
                });
                record.scenes.push({scene: id, viewport: [x0, y0, x1, y1], inked: inked});
              });
              done(record);
            };
            img.src = url;
          });
        });
    })).then(function (records) {
      var pre = document.createElement("pre");
      pre.id = "text-boxes";
      pre.textContent = JSON.stringify(records);
      document.body.appendChild(pre);
    });
  }, 2000);
});
</script>
""".replace("EDGE_PX", str(EDGE_PX))


def with_probe(page: Path, out: Path) -> Path:
    """A copy of ``page`` at ``out`` that, once drawn, writes every plotly figure's text boxes
    and its 3-D scenes' edge pixels into ``<pre id="text-boxes">`` as JSON."""
    text = page.read_text(encoding="utf-8")
    assert text.count("</body>") == 1
    out.write_text(text.replace("</body>", _COLLECT + "</body>"), encoding="utf-8")
    return out


def figures_of(dom: str) -> list[dict]:
    """The records :func:`with_probe`'s script wrote into the rendered ``dom``."""
    found = re.search(r'<pre id="text-boxes">(.*?)</pre>', dom, flags=re.DOTALL)
    assert found, "the probe wrote nothing: plotly did not finish drawing"
    return json.loads(html.unescape(found[1]))


def _overlap(a: list[float], b: list[float]) -> bool:
    width = min(a[2], b[2]) - max(a[0], b[0])
    height = min(a[3], b[3]) - max(a[1], b[1])
    return width > TOUCH_PX and height > TOUCH_PX


def _inside(inner: list[float], outer: list[float]) -> bool:
    return (inner[0] >= outer[0] - TOUCH_PX and inner[1] >= outer[1] - TOUCH_PX
            and inner[2] <= outer[2] + TOUCH_PX and inner[3] <= outer[3] + TOUCH_PX)  # fmt: skip


def problems(records: list[dict]) -> list[str]:
    """What does not fit, one line each: a text outside its figure, two texts that overlap, a
    3-D scene drawn up to an edge of its viewport."""
    found = []
    for fig in records:
        name, texts = fig["title"], fig["texts"]
        for t in texts:
            if not _inside(t["box"], fig["box"]):
                found.append(f"{name}: {t['text']!r} {_px(t['box'])} outside {_px(fig['box'])}")
        for i, a in enumerate(texts):
            for b in texts[i + 1 :]:
                if _overlap(a["box"], b["box"]):
                    found.append(f"{name}: {a['text']!r} {_px(a['box'])} overlaps "
                                 f"{b['text']!r} {_px(b['box'])}")  # fmt: skip
        for scene in fig["scenes"]:
            cut = {side: n for side, n in scene["inked"].items() if n}
            if cut:
                found.append(f"{name}: {scene['scene']} {scene['viewport']} is cut at {cut} "
                             "(pixels drawn on its edge)")  # fmt: skip
    return found


def _px(box: list[float]) -> str:
    return "[" + ", ".join(f"{v:.0f}" for v in box) + "]"

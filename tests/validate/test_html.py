"""The HTML page beside a Markdown report, and the demo report's captions (issue 14).

The page is parsed back with the standard library's HTML parser: every image of the Markdown
must be embedded (a data: URI whose bytes are the PNG file's, byte for byte), no address may
point off the machine, tables and captions must survive.
"""

from __future__ import annotations

import base64
import re
from html.parser import HTMLParser

import pytest

from dragfit.validate.html import to_html, write_html
from dragfit.validate.report import CAPTIONS, caption


VOID = {"img", "meta", "br", "hr", "link"}  # elements without an end tag


class Page(HTMLParser):
    """Collects the tags, image sources, link targets, figure captions and text of a page."""

    def __init__(self):
        super().__init__()
        self.tags, self.images, self.links, self.captions, self.stack = [], [], [], [], []

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        self.tags.append(tag)
        self.stack.append(tag)
        if tag in VOID:
            self.stack.pop()
        if tag == "img":
            self.images.append(attrs["src"])
        if tag == "a":
            self.links.append(attrs["href"])
        if tag == "figcaption":
            self.captions.append("")

    def handle_endtag(self, tag):
        assert self.stack and self.stack[-1] == tag, f"</{tag}> closes <{self.stack[-1] if self.stack else None}>"
        self.stack.pop()

    def handle_data(self, data):
        if "figcaption" in self.stack:
            self.captions[-1] += data


def parse(text: str) -> Page:
    page = Page()
    page.feed(text)
    page.close()
    assert page.stack == [], page.stack  # every element closed
    return page


def png(path, colour: float = 0.5):
    from matplotlib.figure import Figure

    fig = Figure(figsize=(1, 1))
    fig.subplots().plot([0, 1], [0, colour])
    fig.savefig(path, format="png")
    return path


def test_markdown_report_becomes_one_self_contained_page(tmp_path):
    (tmp_path / "figures").mkdir()
    a, b = png(tmp_path / "figures" / "a.png", 0.2), png(tmp_path / "figures" / "b.png", 0.9)
    (tmp_path / "validation.html").write_text("<html></html>")
    md = ("# Report <1>\n\nText with `code`, **bold**, *em* and a [link](validation.md).\n\n"
          "| x [m] | y |\n|---|---|\n| 1 | a&b |\n\n### Fig. 5: forces\n\n![Fig. 5: forces](figures/a.png)\n\n"
          "*Fig. 5.* Normal force [mN].\n\n![plain](figures/b.png)\n\n*not a caption*, an emphasis.\n\n"
          "![Wake: u](figures/a.png)\n\n*Wake.* Water velocity.\n\n- one\n- two\n")
    (tmp_path / "report.md").write_text(md)
    out = write_html(tmp_path / "report.md")
    text = out.read_text()
    page = parse(text)
    # every image embedded, the bytes those of its file
    assert [base64.b64decode(src.split(",", 1)[1]) for src in page.images] == [a.read_bytes(), b.read_bytes(),
                                                                                a.read_bytes()]
    assert all(src.startswith("data:image/png;base64,") for src in page.images)
    assert page.links == ["validation.html"]  # the .md link points at its HTML sibling
    # a label in italics after an image captions it (the paper's numbers, and the demo's Wake figure)
    assert page.captions == ["Fig. 5. Normal force [mN].", "Wake. Water velocity."]
    assert {"table", "th", "td", "h1", "h3", "code", "strong", "em", "ul", "li", "figure"} <= set(page.tags)
    assert "a&amp;b" in text and "Report &lt;1&gt;" in text  # escaped
    assert not re.search(r"(src|href)=\"(https?:)?//", text)  # nothing fetched from a network


def test_a_missing_figure_is_an_error_not_a_broken_page(tmp_path):
    with pytest.raises(FileNotFoundError):
        to_html("![x](nowhere.png)\n", tmp_path)


def test_every_demo_figure_name_has_a_caption_in_paper_order():
    names = ["fig5_forces_straight-1rad", "fig6_lambda_N_convex-2rad", "fig7_lambda_N_norm", "fig8_lambda_T_norm",
             "fig09a_snapshots", "fig09b_velocity", "fig10_sculling_sweep", "fig11_undulation_sweep",
             "fig12_snapshots", "fig14_two_arm_cfd", "fig14_tethered_force", "towed_thrust_1", "wake_water_velocity"]
    got = [caption(n) for n in names]
    assert [g[1] for g in got] == ["Fig. 5", "Fig. 6", "Fig. 7", "Fig. 8", "Fig. 9a", "Fig. 9b", "Fig. 10",
                                   "Fig. 11", "Fig. 12", "Fig. 14", "Fig. 14", "Towed", "Wake"]
    assert [g[0] for g in got] == sorted(g[0] for g in got) and len(CAPTIONS) == len(names)
    assert "straight-1rad" in got[0][3] and "{case}" not in got[1][3]
    assert caption("something_else") is None

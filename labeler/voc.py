"""Pascal VOC XML as LabelImg writes and reads it: one file per image.

LabelImg's fields: `annotation` (attribute `verified="yes"` once verified), `folder`,
`filename`, `path`, `source/database`, `size/width,height,depth`, `segmented`, and per box an
`object` with `name`, `pose`, `truncated`, `difficult`, `bndbox/xmin,ymin,xmax,ymax`.
VOC pixel coordinates are 1-based and inclusive: a box with edges x_min..x_max (0-based,
max exclusive) is written xmin = x_min + 1, xmax = x_max, rounded to whole pixels.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ElementTree
from dataclasses import dataclass

from defusedxml import ElementTree as SafeElementTree
from defusedxml.common import DefusedXmlException

from collector.recording.types import BoxPx


@dataclass(frozen=True)
class VocObject:
    class_name: str
    box: BoxPx  # 0-based, max exclusive, like every box in avil


@dataclass(frozen=True)
class VocAnnotation:
    filename: str
    width_px: int
    height_px: int
    verified: bool
    objects: tuple[VocObject, ...]


class VocError(ValueError):
    """A file that is not a Pascal VOC annotation LabelImg could have written."""


def voc_xml(annotation: VocAnnotation, folder_name: str, image_path: str) -> bytes:
    """The XML document of one image, in LabelImg's layout."""
    root = ElementTree.Element("annotation")
    if annotation.verified:
        root.set("verified", "yes")
    _child(root, "folder", folder_name)
    _child(root, "filename", annotation.filename)
    _child(root, "path", image_path)
    _child(_child(root, "source"), "database", "Unknown")
    size = _child(root, "size")
    _child(size, "width", str(annotation.width_px))
    _child(size, "height", str(annotation.height_px))
    _child(size, "depth", "3")
    _child(root, "segmented", "0")
    for voc_object in annotation.objects:
        element = _child(root, "object")
        _child(element, "name", voc_object.class_name)
        _child(element, "pose", "Unspecified")
        _child(element, "truncated", "0")
        _child(element, "difficult", "0")
        bndbox = _child(element, "bndbox")
        box = voc_object.box
        for tag, value in (
            ("xmin", box.x_min + 1),
            ("ymin", box.y_min + 1),
            ("xmax", box.x_max),
            ("ymax", box.y_max),
        ):
            _child(bndbox, tag, str(round(value)))
    ElementTree.indent(root, space="\t")
    return ElementTree.tostring(root, encoding="utf-8")


def parse_voc(xml: str | bytes) -> VocAnnotation:
    """Read one VOC document: text, or the bytes of a file in the encoding its XML
    declaration names (UTF-8 without one; UTF-16 with a byte order mark). Entity expansion
    and external references are refused."""
    try:
        root = SafeElementTree.fromstring(xml)
    except ElementTree.ParseError as error:
        raise VocError(f"not well-formed XML: {error}") from error
    except DefusedXmlException as error:
        raise VocError(f"XML with entity declarations or external references: {error}") from error
    except UnicodeEncodeError as error:  # text with lone surrogates
        raise VocError(f"text that is not valid Unicode: {error.reason}") from error
    except LookupError as error:
        raise VocError(f"XML declaring an unknown encoding: {error}") from error
    except ValueError as error:  # expat reads no multi-byte encoding but UTF-8 and UTF-16
        raise VocError(f"XML in an encoding the parser cannot read: {error}") from error
    if root.tag != "annotation":
        raise VocError(f"root element is <{root.tag}>, not <annotation>")
    objects = []
    for element in root.findall("object"):
        bndbox = element.find("bndbox")
        if bndbox is None:
            raise VocError("an <object> has no <bndbox>")
        xmin, ymin, xmax, ymax = (_number(bndbox, tag) for tag in ("xmin", "ymin", "xmax", "ymax"))
        objects.append(VocObject(_text(element, "name"), BoxPx(xmin - 1, ymin - 1, xmax, ymax)))
    return VocAnnotation(
        filename=_text(root, "filename"),
        width_px=round(_number(root, "size/width")),
        height_px=round(_number(root, "size/height")),
        verified=root.get("verified") == "yes",
        objects=tuple(objects),
    )


def _child(parent: ElementTree.Element, tag: str, text: str | None = None) -> ElementTree.Element:
    element = ElementTree.SubElement(parent, tag)
    if text is not None:
        element.text = text
    return element


def _text(parent: ElementTree.Element, path: str) -> str:
    element = parent.find(path)
    if element is None or element.text is None:
        raise VocError(f"<{path}> is missing")
    return element.text.strip()


def _number(parent: ElementTree.Element, path: str) -> float:
    text = _text(parent, path)
    try:
        number = float(text)
    except ValueError as error:
        raise VocError(f"<{path}> is not a number: {text[:40]!r}") from error
    if not math.isfinite(number):
        raise VocError(f"<{path}> is not a finite number: {text[:40]!r}")
    return number

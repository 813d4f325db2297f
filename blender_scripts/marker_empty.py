"""Marker empties for the scene builders (build_cabin.py, build_gallery.py): an empty object
with its `seacabin_role` and extra custom properties, the form assets_src/README.md asks for."""

from __future__ import annotations

import bpy


def marker_empty(
    collection: bpy.types.Collection, name: str, role: str, loc, scale, kind="CUBE", **props
) -> bpy.types.Object:
    e = bpy.data.objects.new(name, None)
    e.empty_display_type, e.empty_display_size = kind, 1.0
    e.location, e.scale = loc, scale
    e["seacabin_role"] = role
    for k, v in props.items():
        e[k] = v
    collection.objects.link(e)
    return e

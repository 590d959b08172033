"""The message definitions, read from the repository's idl/msg/*.idl.

The .idl files are the single source of the message types: the C++ build
generates its structs from them with bridge/codegen/mosaic_idl.py, and this
module reads them with the same parser, so a field added there reaches Python
without another edit. MOSAIC_IDL_DIR overrides where the files are looked for
(an installed package ships its copy, see mosaic_dds.share).
"""
import os
from pathlib import Path

from . import share


def idl_dir() -> Path:
    return Path(os.environ.get("MOSAIC_IDL_DIR", share.path("msg")))


def messages() -> dict:
    """{type name: [(kind, field), ...]} in IDL order; kind is one of the
    parser's: boolean, uint32, uint64, int32, double, float64, string,
    seq_double, seq_string."""
    parser = share.module("mosaic_idl")
    out = {}
    for f in sorted(idl_dir().glob("*.idl")):
        name, fields = parser.parse(str(f))
        out[name] = fields
    if not out:
        raise SystemExit(f"mosaic_dds: no .idl files in {idl_dir()}")
    return out


def wire_type_name(name: str) -> str:
    """The ROS 2 type name on the wire, e.g. mosaic_msgs::msg::dds_::State_."""
    return f"mosaic_msgs::msg::dds_::{name}_"

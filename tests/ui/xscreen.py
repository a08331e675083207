"""The X server's own image of its screen: Xvfb started with `-fbdir DIR` keeps screen 0 in
DIR/Xvfb_screen0 as an XWD file (X Window Dump, version 7), updated as clients draw. Reading it
gives what the X server shows, whatever a client's OpenGL read-back returns (Blender 4.3's and
5.2's `screen.screenshot` give a black image on Xvfb with Mesa's llvmpipe).
"""

import struct
from pathlib import Path

import numpy as np

# XWDFileHeader: 25 unsigned 32-bit fields, big-endian, then the window's name up to
# header_size, then ncolors colour entries of 12 bytes, then the pixels.
_FIELDS = (
    "header_size file_version pixmap_format pixmap_depth pixmap_width pixmap_height xoffset"
    " byte_order bitmap_unit bitmap_bit_order bitmap_pad bits_per_pixel bytes_per_line"
    " visual_class red_mask green_mask blue_mask bits_per_rgb colormap_entries ncolors"
    " window_width window_height window_x window_y window_bdrwidth"
).split()
_Z_PIXMAP, _TRUE_COLOR = 2, 4


def screen_file(fbdir):
    return Path(fbdir) / "Xvfb_screen0"


def read(path):
    """Screen 0 as a (height, width, 3) float array in 0..1, top row first. Raises ValueError
    for an XWD file of another kind than Xvfb's 24-bit true-colour one (32 bits a pixel)."""
    data = Path(path).read_bytes()
    header = dict(zip(_FIELDS, struct.unpack(">25I", data[:100]), strict=True))
    kind = (header["file_version"], header["pixmap_format"], header["visual_class"])
    if kind != (7, _Z_PIXMAP, _TRUE_COLOR) or header["bits_per_pixel"] != 32:
        raise ValueError(f"{path}: not a 32-bit true-colour XWD screen ({header})")
    width, height = header["pixmap_width"], header["pixmap_height"]
    stride = header["bytes_per_line"]
    offset = header["header_size"] + 12 * header["ncolors"]
    rows = np.frombuffer(data, np.uint8, stride * height, offset).reshape(height, stride)
    # Each pixel one 32-bit word in the file's byte order, the channels where the masks say.
    order = "<" if header["byte_order"] == 0 else ">"
    words = rows[:, : 4 * width].copy().view(order + "u4").reshape(height, width)
    channels = []
    for mask in (header["red_mask"], header["green_mask"], header["blue_mask"]):
        shift = (mask & -mask).bit_length() - 1
        channels.append((words & mask) >> shift)
    return np.stack(channels, axis=2).astype(np.float32) / 255.0

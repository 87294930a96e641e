#!/usr/bin/env python3
"""png_margins.py FILE.png MIN_PX -- checks that nothing is drawn within MIN_PX
pixels of the left and right edges of a PNG (a legend or a label cut off at
the edge of the figure would be): every pixel of those columns has the
colour of the top-left pixel (the background).  Decodes 8-bit RGB/RGBA
non-interlaced PNGs (what PLplot's cairo driver writes) with zlib alone.
Prints the free margins; exit 0 when both are at least MIN_PX."""
import struct
import sys
import zlib


def decode(path):
    data = open(path, 'rb').read()
    assert data[:8] == b'\x89PNG\r\n\x1a\n', 'not a PNG'
    pos, idat, hdr = 8, b'', None
    while pos < len(data):
        n, kind = struct.unpack('>I4s', data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + n]
        if kind == b'IHDR':
            hdr = struct.unpack('>IIBBBBB', body)
        elif kind == b'IDAT':
            idat += body
        pos += 12 + n
    w, h, depth, ctype, _, _, interlace = hdr
    assert depth == 8 and ctype in (2, 6) and interlace == 0, hdr
    bpp = 3 if ctype == 2 else 4
    raw, stride, rows, prev = zlib.decompress(idat), w * bpp, [], bytearray(w * bpp)
    for y in range(h):
        f, line = raw[y * (stride + 1)], bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for i in range(stride):
            a = line[i - bpp] if i >= bpp else 0
            b, c = prev[i], prev[i - bpp] if i >= bpp else 0
            if f == 1:
                line[i] = (line[i] + a) & 255
            elif f == 2:
                line[i] = (line[i] + b) & 255
            elif f == 3:
                line[i] = (line[i] + (a + b) // 2) & 255
            elif f == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                line[i] = (line[i] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        rows.append(line)
        prev = line
    return w, h, bpp, rows


def main():
    path, need = sys.argv[1], int(sys.argv[2])
    w, h, bpp, rows = decode(path)
    bg = bytes(rows[0][:bpp])

    def used(x):
        return any(bytes(r[x * bpp:(x + 1) * bpp]) != bg for r in rows)

    left = next((x for x in range(w) if used(x)), w)
    right = next((x for x in range(w) if used(w - 1 - x)), w)
    print('    %s: %dx%d, nothing drawn within %d px of the left edge, %d px of the right'
          % (path, w, h, left, right))
    sys.exit(0 if left >= need and right >= need else 1)


main()

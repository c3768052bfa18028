# Cross-check of the PNG writer with python's zlib (an inflater independent of ours):
# chunk CRCs, one zlib stream in the IDAT chunks, its length for the image size and colour type.
import struct, sys, zlib
bad = 0
for path in sys.argv[1:]:
    d = open(path, 'rb').read()
    ok = d[:8] == b'\x89PNG\r\n\x1a\n'
    pos, idat, w, h, ct = 8, b'', 0, 0, 0
    while ok and pos + 12 <= len(d):
        n, = struct.unpack('>I', d[pos:pos + 4])
        typ = d[pos + 4:pos + 8]
        ok = zlib.crc32(d[pos + 4:pos + 8 + n]) & 0xffffffff == struct.unpack('>I', d[pos + 8 + n:pos + 12 + n])[0]
        if typ == b'IHDR': w, h, _, ct = struct.unpack('>IIBB', d[pos + 8:pos + 18])
        if typ == b'IDAT': idat += d[pos + 8:pos + 8 + n]
        pos += 12 + n
    try:
        raw = zlib.decompress(idat)
        ok = ok and len(raw) == h * (1 + w * (3 if ct == 2 else 1))
    except zlib.error:
        ok = False
    print('%-32s %dx%d %8d bytes %s' % (path, w, h, len(d), 'ok' if ok else 'BAD'))
    bad += not ok
print('%d passed, %d failed' % (len(sys.argv) - 1 - bad, bad))
sys.exit(1 if bad else 0)

#!/usr/bin/env python3
# Usage: long_camera_file.py SHORT.mat LONG.mat K (docs/benchmarks.md, "Streaming").
# Makes a long camera file from a short one: frame j of K takes source frame round(j * (n-1) / (K-1))
# and a time spread evenly over the source's time range, so every frame has a rotation.
import struct, sys, zlib
src, dst, K = sys.argv[1], sys.argv[2], int(sys.argv[3])
data = open(src, 'rb').read()
off = 128; elems = []
while off < len(data):
    t, n = struct.unpack_from('<II', data, off)
    elems.append(zlib.decompress(data[off + 8: off + 8 + n]))
    off += 8 + n
cam, ts = elems
h, w, c, n = struct.unpack_from('<iiii', cam, 8 + 16 + 8)
frame = h * w * 3
planar = cam[64: 64 + n * frame]
t = struct.unpack_from('<%dd' % n, ts, 56)
print(h, w, n, t[0], t[-1])
out = open(dst, 'wb')
out.write(b'MATLAB 5.0 MAT-file, written by mkcam.py'.ljust(116, b' ') + b'\0' * 8 + b'\x00\x01IM')
def element(parts_iter):
    pos = out.tell(); out.write(b'\0' * 8)
    z = zlib.compressobj(6); size = 0
    for p in parts_iter:
        b = z.compress(p); out.write(b); size += len(b)
    b = z.flush(); out.write(b); size += len(b)
    end = out.tell(); out.seek(pos); out.write(struct.pack('<II', 15, size)); out.seek(end)
def cam_parts():
    body = K * frame
    yield struct.pack('<II', 14, 16 + 24 + 8 + 8 + body)
    yield struct.pack('<IIII', 6, 8, 9, 0)
    yield struct.pack('<IIiiii', 5, 16, h, w, 3, K)
    yield struct.pack('<I', (3 << 16) | 1) + b'cam\0'
    yield struct.pack('<II', 2, body)
    for j in range(K):
        k = round(j * (n - 1) / (K - 1))
        yield planar[k * frame:(k + 1) * frame]
def ts_parts():
    yield struct.pack('<II', 14, 16 + 16 + 8 + 8 + 8 * K)
    yield struct.pack('<IIII', 6, 8, 6, 0)
    yield struct.pack('<IIii', 5, 8, 1, K)
    yield struct.pack('<I', (2 << 16) | 1) + b'ts\0\0'
    yield struct.pack('<II', 9, 8 * K)
    yield struct.pack('<%dd' % K, *[t[0] + (t[-1] - t[0]) * j / (K - 1) for j in range(K)])
element(cam_parts()); element(ts_parts()); out.close()

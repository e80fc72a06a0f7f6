#!/usr/bin/env python3
# Usage: vicon_to_video_clock.py viconRotN.mat OUT.csv T0 (docs/benchmarks.md, "Streaming").
# Vicon rotations -> rotation CSV (t,qw,qx,qy,qz) with times shifted by -t0 (the video clock).
import math, struct, sys, zlib
data = open(sys.argv[1], 'rb').read(); t0 = float(sys.argv[3])
off = 128; vars = {}
while off < len(data):
    t, n = struct.unpack_from('<II', data, off)
    body = zlib.decompress(data[off + 8: off + 8 + n]) if t == 15 else data[off + 8: off + 8 + n]
    off += 8 + n + ((8 - n % 8) % 8 if t == 14 else 0)
    p = 8 + 16
    dt, dn = struct.unpack_from('<II', body, p); dims = struct.unpack_from('<%di' % (dn // 4), body, p + 8)
    p += 8 + dn + (8 - dn % 8) % 8
    w0 = struct.unpack_from('<I', body, p)[0]
    if w0 >> 16: name = body[p + 4: p + 4 + (w0 >> 16)].decode(); p += 8
    else:
        ln = struct.unpack_from('<I', body, p + 4)[0]; name = body[p + 8: p + 8 + ln].decode(); p += 8 + ln + (8 - ln % 8) % 8
    typ, ln = struct.unpack_from('<II', body, p)
    assert typ == 9, (name, typ)
    vars[name] = (dims, struct.unpack_from('<%dd' % (ln // 8), body, p + 8))
dims, rots = vars['rots']; _, ts = vars['ts']
N = dims[2]
with open(sys.argv[2], 'w') as f:
    f.write('t,qw,qx,qy,qz\n')
    for k in range(N):
        R = [[rots[k * 9 + c * 3 + r] for c in range(3)] for r in range(3)]
        if any(math.isnan(x) for row in R for x in row): continue
        tr = R[0][0] + R[1][1] + R[2][2]
        if tr > 0:
            s = math.sqrt(tr + 1.0) * 2; w = 0.25 * s; x = (R[2][1] - R[1][2]) / s; y = (R[0][2] - R[2][0]) / s; z = (R[1][0] - R[0][1]) / s
        elif R[0][0] > R[1][1] and R[0][0] > R[2][2]:
            s = math.sqrt(1.0 + R[0][0] - R[1][1] - R[2][2]) * 2; w = (R[2][1] - R[1][2]) / s; x = 0.25 * s; y = (R[0][1] + R[1][0]) / s; z = (R[0][2] + R[2][0]) / s
        elif R[1][1] > R[2][2]:
            s = math.sqrt(1.0 + R[1][1] - R[0][0] - R[2][2]) * 2; w = (R[0][2] - R[2][0]) / s; x = (R[0][1] + R[1][0]) / s; y = 0.25 * s; z = (R[1][2] + R[2][1]) / s
        else:
            s = math.sqrt(1.0 + R[2][2] - R[0][0] - R[1][1]) * 2; w = (R[1][0] - R[0][1]) / s; x = (R[0][2] + R[2][0]) / s; y = (R[1][2] + R[2][1]) / s; z = 0.25 * s
        n = math.sqrt(w*w+x*x+y*y+z*z)
        f.write('%.6f,%.9f,%.9f,%.9f,%.9f\n' % (ts[k] - t0, w/n, x/n, y/n, z/n))

#!/usr/bin/env python3
"""`ves anatomy import` on centrelines written by VTK's own vtkXMLPolyDataWriter (run by
tests/python/run.sh).

Writes an S-curve/helix centreline with a `MaximumInscribedSphereRadius` point array in every
encoding VMTK and 3D Slicer produce (ascii; binary; binary + zlib with UInt32 and UInt64
headers; appended raw and base64, each with and without zlib; big-endian), with Float32 and
Float64 points, Int32 and Int64 connectivity, the points stored out of order and a second,
shorter line (so the order must come from the longest line's connectivity), in mm and in m.
Each is imported with `ves anatomy import --curve polyline --out FRAGMENT` and the fragment's
points and radius table are compared with the generated values: 1e-7 m for Float32 data
(2.5 ulp of 400 mm in single precision), 1e-10 m for Float64. A file without the radius array
must fail naming the array.

Environment: VES_BIN (the `ves` binary). Prints the measured figures; exits non-zero if a
check failed.
"""
import math
import os
import subprocess
import sys
import tempfile
import tomllib

import vtk

failures = []


def check(cond, what):
    print(("ok    " if cond else "FAIL  ") + what, flush=True)
    if not cond:
        failures.append(what)


N = 150


def centreline_mm():
    """S-curve in the x-y plane with a helical z component [mm], radius 12-20 mm."""
    pts, radius = [], []
    for k in range(N):
        t = k / (N - 1)
        pts.append((400.0 * t, 50.0 * math.sin(2 * math.pi * t), 30.0 * math.sin(3 * math.pi * t)))
        radius.append(16.0 + 4.0 * math.sin(5 * math.pi * t))
    return pts, radius


def polydata(pts, radius, double_points, int32_cells, with_radius=True):
    """The points stored in a shuffled order, one line through them in order plus a shorter
    branch line, and the radius point array."""
    order = list(range(N))
    # Deterministic shuffle: stored index of centreline point k.
    stored = sorted(order, key=lambda k: (k * 7919) % N)
    where = {k: i for i, k in enumerate(stored)}
    points = vtk.vtkPoints()
    points.SetDataType(vtk.VTK_DOUBLE if double_points else vtk.VTK_FLOAT)
    arr = vtk.vtkDoubleArray()
    arr.SetName("MaximumInscribedSphereRadius")
    for k in stored:
        points.InsertNextPoint(*pts[k])
        arr.InsertNextValue(radius[k])
    lines = vtk.vtkCellArray()
    if int32_cells:
        lines.Use32BitStorage()
    else:
        lines.Use64BitStorage()
    branch = vtk.vtkPolyLine()
    branch.GetPointIds().SetNumberOfIds(10)
    for j in range(10):
        branch.GetPointIds().SetId(j, where[60 + j])
    lines.InsertNextCell(branch)
    main = vtk.vtkPolyLine()
    main.GetPointIds().SetNumberOfIds(N)
    for k in range(N):
        main.GetPointIds().SetId(k, where[k])
    lines.InsertNextCell(main)
    pd = vtk.vtkPolyData()
    pd.SetPoints(points)
    pd.SetLines(lines)
    if with_radius:
        pd.GetPointData().AddArray(arr)
    else:
        other = vtk.vtkDoubleArray()
        other.SetName("Radius")
        for k in stored:
            other.InsertNextValue(radius[k])
        pd.GetPointData().AddArray(other)
    return pd


def write(path, pd, mode, compress, header64=True, big_endian=False, base64=False):
    w = vtk.vtkXMLPolyDataWriter()
    w.SetFileName(path)
    w.SetInputData(pd)
    if mode == "ascii":
        w.SetDataModeToAscii()
    elif mode == "binary":
        w.SetDataModeToBinary()
    else:
        w.SetDataModeToAppended()
        if base64:
            w.EncodeAppendedDataOn()
        else:
            w.EncodeAppendedDataOff()
    if compress:
        w.SetCompressorTypeToZLib()
    else:
        w.SetCompressorTypeToNone()
    if header64:
        w.SetHeaderTypeToUInt64()
    else:
        w.SetHeaderTypeToUInt32()
    if big_endian:
        w.SetByteOrderToBigEndian()
    else:
        w.SetByteOrderToLittleEndian()
    assert w.Write() == 1, path


def ves_import(path, units, out):
    return subprocess.run(
        [os.environ["VES_BIN"], "anatomy", "import", path, "--units", units,
         "--curve", "polyline", "--out", out],
        capture_output=True, text=True)


tmp = tempfile.TemporaryDirectory()
pts_mm, r_mm = centreline_mm()

cases = [
    # name, mode, zlib, header64, big endian, appended base64, double points, int32 cells
    ("ascii", "ascii", False, True, False, False, True, False),
    ("binary", "binary", False, True, False, False, False, False),
    ("binary-uint32-header", "binary", False, False, False, False, True, True),
    ("binary-zlib", "binary", True, True, False, False, False, False),
    ("binary-zlib-uint32-header", "binary", True, False, False, False, True, True),
    ("appended-raw", "appended", False, True, False, False, False, False),
    ("appended-raw-zlib", "appended", True, True, False, False, True, True),
    ("appended-base64", "appended", False, True, False, True, False, True),
    ("appended-base64-zlib", "appended", True, False, False, True, True, False),
    ("binary-bigendian", "binary", False, True, True, False, False, False),
    ("appended-raw-zlib-bigendian", "appended", True, False, True, False, True, True),
]

for units in ("mm", "m"):
    scale_in = 1.0 if units == "mm" else 1e-3  # file values from mm
    pts_file = [tuple(c * scale_in for c in p) for p in pts_mm]
    r_file = [r * scale_in for r in r_mm]
    for name, mode, z, h64, be, b64, dbl, i32 in cases:
        if units == "m" and name not in ("ascii", "binary-zlib", "appended-raw"):
            continue
        path = os.path.join(tmp.name, f"{name}-{units}.vtp")
        write(path, polydata(pts_file, r_file, dbl, i32), mode, z, h64, be, b64)
        with open(path, "rb") as f:
            head = f.read().split(b"<AppendedData")[0]  # the XML part
        expect = [f'header_type="UInt{64 if h64 else 32}"',
                  f'byte_order="{"BigEndian" if be else "LittleEndian"}"',
                  f'format="{mode}"']
        if z:
            expect.append('compressor="vtkZLibDataCompressor"')
        check(all(e.encode() in head for e in expect) and (z or b"compressor" not in head),
              f"{name}-{units}.vtp is written with {', '.join(expect)}")
        if mode == "appended":
            with open(path, "rb") as f:
                body = f.read()
            enc = b'encoding="base64"' if b64 else b'encoding="raw"'
            check(enc in body, f"{name}-{units}.vtp has <AppendedData {enc.decode()}>")
        frag = os.path.join(tmp.name, f"{name}-{units}.toml")
        res = ves_import(path, units, frag)
        what = f"{name} ({units}, {'Float64' if dbl else 'Float32'} points, " \
               f"{'Int32' if i32 else 'Int64'} cells)"
        if res.returncode != 0:
            check(False, f"{what}: ves anatomy import failed: {res.stderr.strip()}")
            continue
        with open(frag, "rb") as f:
            colon = tomllib.load(f)["colon"]
        got_p = colon["centreline"]["points"]
        got_r = colon["radius"]["value"]
        check(colon["centreline"]["kind"] == "polyline" and colon["radius"]["kind"] == "table",
              f"{what}: fragment has a polyline and a radius table")
        # Float32 data is rounded in file units; compare in metres.
        single = not dbl
        tol = 1e-7 if single else 1e-10
        want_p = [tuple(c * 1e-3 for c in p) for p in pts_mm]
        want_r = [r * 1e-3 for r in r_mm]
        if len(got_p) != N:
            check(False, f"{what}: {len(got_p)} points, expected {N}")
            continue
        dp = max(abs(a - b) for p, q in zip(got_p, want_p) for a, b in zip(p, q))
        dr = max(abs(a - b) for a, b in zip(got_r, want_r))
        check(dp <= tol and dr <= 1e-10,
              f"{what}: {N} points in line order, max |dx| = {dp:.2e} m, max |dr| = {dr:.2e} m "
              f"(tolerance {tol:.0e} m points, 1e-10 m radius: Float64 array)")

# No radius array: the error names the expected array.
path = os.path.join(tmp.name, "no-radius.vtp")
write(path, polydata(pts_mm, r_mm, True, False, with_radius=False), "binary", True)
res = ves_import(path, "mm", os.path.join(tmp.name, "no-radius.toml"))
check(res.returncode != 0 and "MaximumInscribedSphereRadius" in res.stderr
      and "no lumen radius" in res.stderr and "no-radius.vtp" in res.stderr,
      f"a file without the radius array is refused: {res.stderr.strip()}")

if failures:
    print(f"{len(failures)} check(s) failed", file=sys.stderr)
    sys.exit(1)
print("all anatomy import checks passed")

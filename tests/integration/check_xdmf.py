"""Opens a run's results.xmf in headless ParaView and compares what ParaView reads with the
HDF5 datasets (tests/integration/test_paraview.cpp runs it with pvpython).

For every snapshot time and every temporal block (fluid grid, particles, balls), with both the
Xdmf3 reader (Xdmf3ReaderS) and the legacy XDMF reader: the point and cell counts, the names,
tuple counts and components of the arrays, and the values (fluid cell arrays, point coordinates)
must match the datasets of results.h5. Prints one line per block and reader, "MISMATCH ..." for
each difference, and exits 1 if there was any.

usage: pvpython check_xdmf.py RUN_DIR/results.xmf
"""
import os
import sys

import h5py
import numpy as np
from paraview import servermanager as sm
from paraview.simple import XDMFReader, Xdmf3ReaderS
from vtkmodules.util.numpy_support import vtk_to_numpy

xmf = os.path.abspath(sys.argv[1])
h5 = h5py.File(os.path.join(os.path.dirname(xmf), "results.h5"), "r")
counts = [int(c) for c in h5["grid"].attrs["counts"]]  # nx, ny, nz
cells = counts[0] * counts[1] * counts[2]
points = (counts[0] + 1) * (counts[1] + 1) * (counts[2] + 1)
problems = []


def mismatch(text):
    problems.append(text)
    print("MISMATCH " + text)


def leaves(d):
    """The datasets of a reader's output, in order (both readers nest differently)."""
    if d is None:
        return []
    if d.IsA("vtkDataSet"):
        return [d]
    out = []
    n = d.GetNumberOfBlocks() if d.IsA("vtkMultiBlockDataSet") else d.GetNumberOfPieces()
    for i in range(n):
        out += leaves(d.GetBlock(i) if d.IsA("vtkMultiBlockDataSet") else d.GetPiece(i))
    return out


def expected_blocks(snap):
    """What results.h5 holds for one snapshot: per block, the point/cell counts and arrays."""
    fluid, particles, balls = {}, {}, {}
    for solver in ("dem", "cfd"):
        if solver not in snap:
            continue
        for name, ds in snap[solver].items():
            loc = ds.attrs.get("location", b"").decode()
            if loc == "cell" and ds.shape[:3] == (counts[2], counts[1], counts[0]):
                fluid[solver + "/" + name] = ds
            elif loc == "particle":
                particles[name] = ds
            elif loc == "ball":
                balls[name] = ds
    blocks = []
    if fluid:
        blocks.append(("fluid", points, cells, fluid, None))
    if "position" in particles:
        n = particles["position"].shape[0]
        blocks.append(("particles", n, n, particles, particles["position"]))
    if "ball_position" in balls:
        n = balls["ball_position"].shape[0]
        blocks.append(("balls", n, n, balls, balls["ball_position"]))
    return blocks


def check(reader_name, make):
    reader = make()
    reader.UpdatePipelineInformation()
    times = list(reader.TimestepValues)
    snaps = [h5["snapshots"][k] for k in sorted(h5["snapshots"])]
    want_times = [float(s.attrs["time"][0]) for s in snaps]
    if len(times) != len(want_times):
        mismatch(f"{reader_name}: {len(times)} time steps, results.h5 has {len(want_times)} snapshots")
        return
    if not np.allclose(times, want_times, rtol=1e-12, atol=0):
        mismatch(f"{reader_name}: time steps {times} != snapshot times {want_times}")
    totals = {}
    for snap, t in zip(snaps, times):
        reader.UpdatePipeline(t)
        got = leaves(sm.Fetch(reader))
        want = expected_blocks(snap)
        if len(got) != len(want):
            mismatch(f"{reader_name} t={t}: {len(got)} blocks, results.h5 has {len(want)}")
            continue
        for ds, (block, npts, ncells, arrays, coords) in zip(got, want):
            where = f"{reader_name} t={t} {block}"
            if ds.GetNumberOfPoints() != npts or ds.GetNumberOfCells() != ncells:
                mismatch(f"{where}: {ds.GetNumberOfPoints()} points, {ds.GetNumberOfCells()} cells;"
                         f" results.h5: {npts} points, {ncells} cells")
            data = ds.GetCellData() if block == "fluid" else ds.GetPointData()
            names = {data.GetArrayName(i) for i in range(data.GetNumberOfArrays())}
            wanted = {}
            for key, h in arrays.items():
                if coords is not None and h.name == coords.name:
                    continue
                wanted[key] = h
            if len(names) != len(wanted):
                mismatch(f"{where}: arrays {sorted(names)}; results.h5: {sorted(wanted)}")
            for key, h in wanted.items():
                label = key.replace("/", "_") if block == "fluid" and key.replace("/", "_") in names \
                    else key.split("/")[-1]
                arr = data.GetArray(label)
                if arr is None:
                    mismatch(f"{where}: no array for {h.name}")
                    continue
                comps = 1 if h.ndim == (3 if block == "fluid" else 1) else h.shape[-1]
                rows = ncells if block == "fluid" else npts
                if arr.GetNumberOfTuples() != rows or arr.GetNumberOfComponents() != comps:
                    mismatch(f"{where}: '{label}' has {arr.GetNumberOfTuples()} x "
                             f"{arr.GetNumberOfComponents()}; {h.name} is {h.shape}")
                    continue
                values = vtk_to_numpy(arr).reshape(rows, comps)
                if not np.array_equal(values, np.asarray(h[()], dtype=values.dtype).reshape(rows, comps)):
                    mismatch(f"{where}: '{label}' values differ from {h.name}")
            if coords is not None and ds.GetNumberOfPoints() == npts:
                xyz = vtk_to_numpy(ds.GetPoints().GetData())
                if not np.array_equal(xyz, coords[()]):
                    mismatch(f"{where}: point coordinates differ from {coords.name}")
            seen = totals.setdefault(block, [0, set()])
            seen[0] += 1
            seen[1].add((ds.GetNumberOfPoints(), ds.GetNumberOfCells()))
    for block, (steps, sizes) in totals.items():
        text = ", ".join(f"{p} points, {c} cells" for p, c in sorted(sizes))
        print(f"{reader_name} {block}: {steps} steps, {text}")


check("Xdmf3ReaderS", lambda: Xdmf3ReaderS(FileName=[xmf]))
check("XDMFReader", lambda: XDMFReader(FileNames=[xmf]))
sys.exit(1 if problems else 0)

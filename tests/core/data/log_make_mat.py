#!/usr/bin/env python3
"""Writes the MATLAB test logs for tests/core/log_mat_test.cpp.

Run from this folder: python3 log_make_mat.py (it rewrites every file; the
header of each holds the date, so copy only the files that changed). The values follow closed
forms that the test recomputes independently:
  t_k = 0.004 k,  q_deg_j(t) = 10 sin(2 pi j t),  tau(t) = cos(t) (single).
"""
import numpy as np
import scipy.io

n = 50
t = 0.004 * np.arange(n)
q = np.column_stack([10.0 * np.sin(2 * np.pi * j * t) for j in (1, 2, 3)])
tau = np.cos(t).astype(np.float32)

# A struct like the robot's `rec`: a column, a matrix of columns, a row
# vector in single precision, a scalar and a string (both ignored).
rec = {"t": t.reshape(-1, 1), "q_deg": q, "tau": tau.reshape(1, -1), "Ts": 0.004,
       "label": "run A"}
scipy.io.savemat("log_struct.mat", {"rec": rec}, format="5")

# A matrix with a names cell array and units.
m = 20
data = np.column_stack([0.01 * np.arange(m), np.arange(m) ** 2.0, -np.arange(m, dtype=float)])
scipy.io.savemat("log_matrix.mat", {
    "data": data,
    "names": np.array(["t", "x", "y"], dtype=object),
    "units": np.array(["s", "m", "N"], dtype=object)}, format="5")

# One variable per column, int32 among them.
scipy.io.savemat("log_vectors.mat", {
    "t": 0.5 * np.arange(10),
    "x": np.arange(10, dtype=np.int32) * 3,
    "y": np.exp(-np.arange(10.0)).reshape(-1, 1)}, format="5", oned_as="row")

# Variables of different lengths.
scipy.io.savemat("log_mismatch.mat", {
    "t": 0.1 * np.arange(10), "x": np.zeros(10), "y": np.ones(9)}, format="5")

# Two structs: ambiguous without LogReadOptions::mat_variable.
scipy.io.savemat("log_two_structs.mat", {
    "a": {"t": 0.1 * np.arange(5), "x": np.arange(5.0)},
    "b": {"t": 0.2 * np.arange(4), "y": np.arange(4.0)}}, format="5")

# A NaN in a column.
y = np.arange(6.0)
y[3] = np.nan
scipy.io.savemat("log_nan.mat", {"t": 0.1 * np.arange(6), "y": y}, format="5")

# Variables in another order than the `ilc_columns` list (as v7.3 files
# list them alphabetically), with `ilc_units`.
scipy.io.savemat("log_ordered.mat", {
    "x": 2.0 * np.arange(4), "t": 0.1 * np.arange(4),
    "ilc_columns": np.array(["t", "x"], dtype=object),
    "ilc_units": np.array(["s", "m"], dtype=object)}, format="5")

# The damaged-file tests (log_mat_damage_test.cpp) cut and flip bits in
# these and in the files above. Compressed: every variable a zlib stream.
scipy.io.savemat("log_struct_z.mat", {"rec": rec}, format="5", do_compression=True)
scipy.io.savemat("log_vectors_z.mat", {
    "t": 0.5 * np.arange(10),
    "x": np.arange(10, dtype=np.int32) * 3,
    "y": np.exp(-np.arange(10.0)).reshape(-1, 1)}, format="5", oned_as="row",
    do_compression=True)
# As ilc's WriteLog lays a log out: the column list first, then one double
# column per variable, so that a file cut after any variable still lists
# the columns it lost.
listed = {"ilc_columns": np.array(["t", "q_m1", "q_m2", "tau_1"], dtype=object),
          "ilc_units": np.array(["s", "rad", "rad", "N m"], dtype=object),
          "t": 0.004 * np.arange(n), "q_m1": q[:, 0], "q_m2": q[:, 1],
          "tau_1": tau.astype(np.float64)}
scipy.io.savemat("log_listed.mat", listed, format="5", oned_as="column")
scipy.io.savemat("log_listed_z.mat", listed, format="5", oned_as="column", do_compression=True)

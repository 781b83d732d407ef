//! Writers: results as CSV, NumPy `.npy` and `.npz`.

"""The samples stage: a trajectory at the control rate (t, q, ω, α, jerk and the wrist's joints), read and
written as CSV or NPZ (:mod:`trajgen.samples.trajectory`)."""

# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
# Sourced by demo.sh and test.sh after setup.sh: the environment both run in.
# 2 cores shared by everything: one BLAS/OpenMP thread per process unless told otherwise.
export OMP_NUM_THREADS=${OMP_NUM_THREADS:-1}
export OPENBLAS_NUM_THREADS=${OPENBLAS_NUM_THREADS:-1}
export MPLBACKEND=${MPLBACKEND:-Agg}
# Set by the ROS wheels' bootstrap of another venv's python, it would stop .venv's python from
# setting its own library path.
unset _ROS_WHEELS_BOOTSTRAP_COMPLETE

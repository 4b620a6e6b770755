# lvi::filter: the generic iterated error-state Kalman filter (templated headers, Eigen alone) and
# the degeneracy analysis it calls (degeneracy.cpp: compiled once, docs/reliability.md).
lvi_add_library(NAME filter SOURCES degeneracy.cpp PUBLIC_DEPS lvi::core)

# A program, not a test: run build/bench/cdnc_bench and read its figures.
add_executable(cdnc_bench cdnc_bench.cpp)
target_link_libraries(cdnc_bench PRIVATE cdnc::core cdnc_warnings)
# The batch kernel's entry points are internal to the core library.
target_include_directories(cdnc_bench PRIVATE ${PROJECT_SOURCE_DIR}/core/src)

# A program, not a test: a straightforward single-file scalar port of docs/spec/MODEL.md's
# on-line tuning (standard library only), the yardstick of the README's benchmark table;
# bench/port_compare.py times it against `cdnc tune`.
add_executable(cdnc_scalar_port scalar_port.cpp)
target_compile_features(cdnc_scalar_port PRIVATE cxx_std_17)
target_link_libraries(cdnc_scalar_port PRIVATE cdnc_warnings)

# A program, not a test: each optimiser's overhead outside the batch kernels (docs/tuning.md,
# "Optimisers compared").
add_executable(cdnc_optimizer_bench optimizer_bench.cpp)
target_link_libraries(cdnc_optimizer_bench PRIVATE cdnc::core cdnc_warnings)

# A program, not a test: cdnc-server holding N live event streams, its health latency, RSS per
# stream and threads beside them (docs/benchmarks.md, "Event streams").
add_executable(cdnc_streams_bench streams.cpp)
target_compile_features(cdnc_streams_bench PRIVATE cxx_std_20)
target_link_libraries(cdnc_streams_bench PRIVATE Threads::Threads cdnc_warnings)

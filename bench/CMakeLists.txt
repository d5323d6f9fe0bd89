# A program, not a test: run build/bench/cdnc_bench and read its figures.
add_executable(cdnc_bench cdnc_bench.cpp)
target_link_libraries(cdnc_bench PRIVATE cdnc::core cdnc_warnings)

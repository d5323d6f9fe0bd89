# A program, not a test: run build/bench/cdnc_bench and read its figures.
add_executable(cdnc_bench cdnc_bench.cpp)
target_link_libraries(cdnc_bench PRIVATE cdnc::core cdnc_warnings)
# The batch kernel's entry points are internal to the core library.
target_include_directories(cdnc_bench PRIVATE ${PROJECT_SOURCE_DIR}/core/src)

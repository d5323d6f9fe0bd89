# Endpoint tests: each test case starts the real cdnc-server on a free loopback port, talks
# HTTP and SSE to it, and stops it.
find_package(doctest REQUIRED)
find_package(PkgConfig REQUIRED)
if(NOT TARGET PkgConfig::HTTPLIB)
  pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
endif()
include(doctest)
find_package(SQLite3 REQUIRED)

add_executable(endpoint_tests
  main.cpp
  server_process.cpp
  test_api.cpp
  test_errors.cpp
  test_events.cpp
  test_hardening.cpp
  test_doors.cpp
  test_capacity.cpp
  test_lifecycle.cpp
  test_controllers.cpp
  test_studies.cpp
  test_persistence.cpp
  test_pool.cpp
  test_paths.cpp
  test_mpc.cpp
  test_plant.cpp
)
target_compile_features(endpoint_tests PRIVATE cxx_std_20)
target_compile_definitions(endpoint_tests PRIVATE CDNC_SERVER_BIN="$<TARGET_FILE:cdnc-server>")
# Under a sanitizer the tests check behaviour, not time (server_process.hpp, timing_asserted),
# and a test may take several times as long.
set(endpoint_timeout 60)
if(CDNC_SANITIZE)
  target_compile_definitions(endpoint_tests PRIVATE CDNC_SANITIZED=1)
  set(endpoint_timeout 300)
endif()
target_link_libraries(endpoint_tests PRIVATE
  doctest::doctest PkgConfig::HTTPLIB SQLite::SQLite3 nlohmann_json::nlohmann_json Threads::Threads cdnc_warnings)
add_dependencies(endpoint_tests cdnc-server)

doctest_discover_tests(endpoint_tests
  TEST_PREFIX "endpoint: "
  PROPERTIES LABELS endpoint TIMEOUT ${endpoint_timeout})

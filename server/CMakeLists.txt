# cdnc-server: the REST API, live event streams and static files around cdnc::io / cdnc::core.
find_package(PkgConfig REQUIRED)
# Debian's cpp-httplib ships no CMake config; its .pc carries the -D flags that must match the
# compiled library's class layout.
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
find_package(spdlog REQUIRED)
find_package(SQLite3 REQUIRED)
find_package(OpenSSL REQUIRED)  # the TLS cipher suites are set on the SSL_CTX (tls_transport.cpp)

add_library(cdnc_server
  src/api/api.cpp
  src/api/compare.cpp
  src/api/config.cpp
  src/api/controllers.cpp
  src/api/docs.cpp
  src/api/metrics.cpp
  src/api/paths.cpp
  src/api/runs.cpp
  src/api/simulate.cpp
  src/api/studies.cpp
  src/api/optimizers.cpp
  src/api/views.cpp
  src/http/access.cpp
  src/http/connection_server.cpp
  src/http/event_stream.cpp
  src/http/head_waiter.cpp
  src/http/http_server.cpp
  src/http/routing.cpp
  src/http/stream_loop.cpp
  src/http/tls_transport.cpp
  src/jobs/events.cpp
  src/jobs/job_table.cpp
  src/jobs/run.cpp
  src/jobs/run_execution.cpp
  src/jobs/run_manager.cpp
  src/jobs/study_manager.cpp
  src/store/memory_store.cpp
  src/store/sqlite_store.cpp
  src/server_config.cpp
  src/timestamp.cpp
)
add_library(cdnc::server ALIAS cdnc_server)
# Public: what main.cpp needs (include/cdnc/server/). Private: the rooms of src/, included from
# src ("jobs/run_manager.hpp"); docs/development.md, "The server's rooms".
target_include_directories(cdnc_server PUBLIC include PRIVATE src)
target_compile_features(cdnc_server PUBLIC cxx_std_20)
target_compile_definitions(cdnc_server PRIVATE CDNC_VERSION="${PROJECT_VERSION}")
target_link_libraries(cdnc_server
  PRIVATE OpenSSL::SSL
  PUBLIC cdnc::io spdlog::spdlog Threads::Threads
  PRIVATE PkgConfig::HTTPLIB SQLite::SQLite3 cdnc_warnings)

add_executable(cdnc-server main.cpp)
target_link_libraries(cdnc-server PRIVATE cdnc_server cdnc_warnings)
install(TARGETS cdnc-server RUNTIME DESTINATION bin)

# The web root (with the OpenAPI document) sits at ../share/cdnc/web from the executable, the
# way cdnc-server finds it: installed, and in the build tree through a link to the source's web/.
install(DIRECTORY ${PROJECT_SOURCE_DIR}/web/ DESTINATION share/cdnc/web
        PATTERN "README.md" EXCLUDE)
# The user guide beside it: the dashboard links its explanations to /docs/*.md.
install(DIRECTORY ${PROJECT_SOURCE_DIR}/docs/ DESTINATION share/cdnc/docs)
# The example routes beside it: the dashboard's path editor offers /examples/paths/*.csv.
install(DIRECTORY ${PROJECT_SOURCE_DIR}/examples/ DESTINATION share/cdnc/examples)
file(MAKE_DIRECTORY ${CMAKE_BINARY_DIR}/share/cdnc)
file(CREATE_LINK ${PROJECT_SOURCE_DIR}/web ${CMAKE_BINARY_DIR}/share/cdnc/web SYMBOLIC)

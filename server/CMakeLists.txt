# cdnc-server: the REST API, live event streams and static files around cdnc::io / cdnc::core.
find_package(PkgConfig REQUIRED)
# Debian's cpp-httplib ships no CMake config; its .pc carries the -D flags that must match the
# compiled library's class layout.
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
find_package(spdlog REQUIRED)
find_package(SQLite3 REQUIRED)

add_library(cdnc_server
  src/access.cpp
  src/event_stream.cpp
  src/events.cpp
  src/connection_server.cpp
  src/http_server.cpp
  src/metrics.cpp
  src/routes.cpp
  src/routes_controllers.cpp
  src/routes_studies.cpp
  src/study_manager.cpp
  src/run.cpp
  src/run_manager.cpp
  src/run_store_memory.cpp
  src/run_store_sqlite.cpp
  src/server_config.cpp
  src/timestamp.cpp
)
add_library(cdnc::server ALIAS cdnc_server)
target_include_directories(cdnc_server PUBLIC include PRIVATE src)
target_compile_features(cdnc_server PUBLIC cxx_std_20)
target_compile_definitions(cdnc_server PRIVATE CDNC_VERSION="${PROJECT_VERSION}")
target_link_libraries(cdnc_server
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

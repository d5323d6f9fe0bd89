# Fuzzing what a client sends, with a seed corpus each:
#  - documents (corpus/): a request body on its way to a configuration (cdnc::io parsing and
#    validation);
#  - heads (heads/): a request head through the server's framing rule, against a reading of
#    RFC 9112 of its own (smuggling: two lengths, length and chunked, folds, bare CR or LF).
# In every build a replay program runs each entry point over its corpus (ctest fuzz.replay,
# fuzz.replay_heads), so a regression input fails any test run; with -DCDNC_FUZZ=ON and clang
# the libFuzzer targets run too (ctest fuzz.documents for CDNC_FUZZ_SECONDS, fuzz.heads for
# half of it).
add_executable(cdnc_fuzz_replay fuzz_documents.cpp replay_main.cpp)
target_link_libraries(cdnc_fuzz_replay PRIVATE cdnc::io cdnc_warnings)
add_test(NAME fuzz.replay COMMAND cdnc_fuzz_replay ${CMAKE_CURRENT_SOURCE_DIR}/corpus)
set_tests_properties(fuzz.replay PROPERTIES LABELS fuzz)

# The framing rule is the server's own (server/src/http): reached through its private headers.
if(NOT TARGET PkgConfig::HTTPLIB)
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
endif()
function(cdnc_heads_target name)
  add_executable(${name} fuzz_request_heads.cpp ${ARGN})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/server/src)
  target_link_libraries(${name} PRIVATE cdnc_server PkgConfig::HTTPLIB cdnc_warnings)
endfunction()
cdnc_heads_target(cdnc_fuzz_replay_heads replay_main.cpp)
add_test(NAME fuzz.replay_heads COMMAND cdnc_fuzz_replay_heads ${CMAKE_CURRENT_SOURCE_DIR}/heads)
set_tests_properties(fuzz.replay_heads PROPERTIES LABELS fuzz)

if(CDNC_FUZZ)
  add_executable(cdnc_fuzz_documents fuzz_documents.cpp)
  target_link_libraries(cdnc_fuzz_documents PRIVATE cdnc::io cdnc_warnings)
  target_link_options(cdnc_fuzz_documents PRIVATE -fsanitize=fuzzer)
  # New inputs go to the build tree; the repository's corpus is only read.
  set(work ${CMAKE_CURRENT_BINARY_DIR}/work-corpus)
  set(artifacts ${CMAKE_CURRENT_BINARY_DIR}/artifacts/)
  file(MAKE_DIRECTORY ${work} ${artifacts})
  add_test(NAME fuzz.documents
    COMMAND cdnc_fuzz_documents -max_total_time=${CDNC_FUZZ_SECONDS} -timeout=10 -rss_limit_mb=2048
            -max_len=65536 -print_final_stats=1 -artifact_prefix=${artifacts}
            ${work} ${CMAKE_CURRENT_SOURCE_DIR}/corpus)
  math(EXPR fuzz_timeout "${CDNC_FUZZ_SECONDS} + 120")
  set_tests_properties(fuzz.documents PROPERTIES LABELS fuzz TIMEOUT ${fuzz_timeout} RUN_SERIAL TRUE)

  cdnc_heads_target(cdnc_fuzz_heads)
  target_link_options(cdnc_fuzz_heads PRIVATE -fsanitize=fuzzer)
  set(heads_work ${CMAKE_CURRENT_BINARY_DIR}/work-heads)
  file(MAKE_DIRECTORY ${heads_work})
  math(EXPR heads_seconds "${CDNC_FUZZ_SECONDS} / 2")
  add_test(NAME fuzz.heads
    COMMAND cdnc_fuzz_heads -max_total_time=${heads_seconds} -timeout=10 -rss_limit_mb=2048
            -max_len=4096 -print_final_stats=1 -artifact_prefix=${artifacts}
            ${heads_work} ${CMAKE_CURRENT_SOURCE_DIR}/heads)
  math(EXPR heads_timeout "${heads_seconds} + 120")
  set_tests_properties(fuzz.heads PROPERTIES LABELS fuzz TIMEOUT ${heads_timeout} RUN_SERIAL TRUE)
endif()

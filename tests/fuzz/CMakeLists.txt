# Fuzzing the path from a request body to a configuration (cdnc::io parsing and validation).
#   cdnc_fuzz_replay DIR|FILE…  runs the entry point over the seed corpus in every build
#                               (ctest fuzz.replay), so a regression input fails any test run;
#   cdnc_fuzz_documents         the libFuzzer target, with -DCDNC_FUZZ=ON and clang
#                               (ctest fuzz.documents runs it for CDNC_FUZZ_SECONDS).
add_executable(cdnc_fuzz_replay fuzz_documents.cpp replay_main.cpp)
target_link_libraries(cdnc_fuzz_replay PRIVATE cdnc::io cdnc_warnings)
add_test(NAME fuzz.replay COMMAND cdnc_fuzz_replay ${CMAKE_CURRENT_SOURCE_DIR}/corpus)
set_tests_properties(fuzz.replay PROPERTIES LABELS fuzz)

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
endif()

# The docs say only what exists (tests/docs/check_docs.py): README.md's and docs/'s links,
# anchors and images resolve, and every CLI flag and configuration field they name is real.
set(CDNC_SYSTEM_PYTHON /usr/bin/python3 CACHE FILEPATH "Python with python3-jsonschema and python3-prometheus-client")
if(CDNC_BUILD_BENCH)
  set(docs_bench $<TARGET_FILE:cdnc_bench>)
else()
  set(docs_bench -)
endif()
add_test(NAME docs.check
  COMMAND ${CDNC_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_docs.py ${PROJECT_SOURCE_DIR}
          $<TARGET_FILE:cdnc> $<TARGET_FILE:cdnc-server> ${docs_bench} ${PROJECT_SOURCE_DIR}/web)
set_tests_properties(docs.check PROPERTIES LABELS docs TIMEOUT 60)

# The README's Python block and its curl examples with a stated answer, run against the server.
add_test(NAME docs.readme
  COMMAND ${CDNC_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_readme.py ${PROJECT_SOURCE_DIR}
          $<TARGET_FILE:cdnc-server> ${PROJECT_SOURCE_DIR}/web)
set_tests_properties(docs.readme PROPERTIES LABELS docs TIMEOUT 120)

# The figures the docs quote for a configuration (MSEs, RMS errors, stream sizes, the compare
# answer, the studies' medians), measured again with this build by scripts/docs_figures.py: a
# figure that drifted fails, naming the doc, the figure and both values (`--write` mends them).
add_test(NAME docs.figures
  COMMAND ${CDNC_SYSTEM_PYTHON} ${PROJECT_SOURCE_DIR}/scripts/docs_figures.py
          $<TARGET_FILE:cdnc> $<TARGET_FILE:cdnc-server> ${PROJECT_SOURCE_DIR}/web --root ${PROJECT_SOURCE_DIR})
set_tests_properties(docs.figures PROPERTIES LABELS docs TIMEOUT 900)

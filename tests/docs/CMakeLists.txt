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

# docs/plant.md's scorecard of the four kinds on four plants is what this build prints
# (scripts/plant_table.py check; `scripts/plant_table.py table` writes it).
add_test(NAME docs.plant
  COMMAND ${CDNC_SYSTEM_PYTHON} ${PROJECT_SOURCE_DIR}/scripts/plant_table.py --cdnc $<TARGET_FILE:cdnc>
          check ${PROJECT_SOURCE_DIR}/docs/plant.md)
set_tests_properties(docs.plant PROPERTIES LABELS docs TIMEOUT 300)

# docs/tuning.md's optimiser tables (the comparison, xNES's defaults, the overhead) are what the
# stored runs in docs/data render, and each setting's first seed runs again to the same final
# MSEs with this build (scripts/optimizer_table.py --check).
add_test(NAME docs.optimizers
  COMMAND ${CDNC_SYSTEM_PYTHON} ${PROJECT_SOURCE_DIR}/scripts/optimizer_table.py --cdnc $<TARGET_FILE:cdnc> --check)
set_tests_properties(docs.optimizers PROPERTIES LABELS docs TIMEOUT 900)

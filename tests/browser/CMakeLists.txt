# The browser tests of the dashboard (web/): Debian's chromium, headless, driven by playwright-core
# from npm, against the real cdnc-server on a free loopback port. Needs, before ctest:
#   apt-get install -y chromium nodejs npm
#   npm ci && npm run vendor        # in the repository root: playwright-core, uPlot → web/vendor/
# Screenshots and downloads land in test-artifacts/browser/.
#   ctest -L browser --output-on-failure
find_program(NODE_PROGRAM node REQUIRED)
add_test(NAME browser.dashboard
  COMMAND ${NODE_PROGRAM} ${CMAKE_CURRENT_SOURCE_DIR}/dashboard.test.mjs
          --server $<TARGET_FILE:cdnc-server>
          --web-root ${PROJECT_SOURCE_DIR}/web
          --artifacts ${PROJECT_SOURCE_DIR}/test-artifacts/browser
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(browser.dashboard PROPERTIES
  LABELS browser
  TIMEOUT 240
  # It times the default run (issue 4: done within 20 s): keep other tests off the 2 cores.
  RUN_SERIAL TRUE)

# The controller comparison (issue 8): kind selector, Compare controllers, scorecard and its CSV.
add_test(NAME browser.compare
  COMMAND ${NODE_PROGRAM} ${CMAKE_CURRENT_SOURCE_DIR}/compare.test.mjs
          --server $<TARGET_FILE:cdnc-server>
          --web-root ${PROJECT_SOURCE_DIR}/web
          --artifacts ${PROJECT_SOURCE_DIR}/test-artifacts/browser
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(browser.compare PROPERTIES
  LABELS browser
  TIMEOUT 240
  RUN_SERIAL TRUE)

# The swarm views (issue 12): swarm and weights figures, live, and the side panel of a picked time.
add_test(NAME browser.swarm
  COMMAND ${NODE_PROGRAM} ${CMAKE_CURRENT_SOURCE_DIR}/swarm.test.mjs
          --server $<TARGET_FILE:cdnc-server>
          --web-root ${PROJECT_SOURCE_DIR}/web
          --artifacts ${PROJECT_SOURCE_DIR}/test-artifacts/browser
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(browser.swarm PROPERTIES
  LABELS browser
  TIMEOUT 240
  RUN_SERIAL TRUE)

# The robustness study view (issue 11): prefill, start, live figures, done.
add_test(NAME browser.study
  COMMAND ${NODE_PROGRAM} ${CMAKE_CURRENT_SOURCE_DIR}/study.test.mjs
          --server $<TARGET_FILE:cdnc-server>
          --web-root ${PROJECT_SOURCE_DIR}/web
          --artifacts ${PROJECT_SOURCE_DIR}/test-artifacts/browser
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(browser.study PROPERTIES
  LABELS browser
  TIMEOUT 240
  RUN_SERIAL TRUE)

# The dashboard's first hour (issue 24) and the first study (issue 17, item 2): reload mid-run,
# stable colours, every error at once, failures explained, a phone tap, axe-core in four states.
# About 40–90 s with the load, much of it the prefilled study of 200 re-tuned trials.
add_test(NAME browser.firsthour
  COMMAND ${NODE_PROGRAM} ${CMAKE_CURRENT_SOURCE_DIR}/firsthour.test.mjs
          --server $<TARGET_FILE:cdnc-server>
          --web-root ${PROJECT_SOURCE_DIR}/web
          --artifacts ${PROJECT_SOURCE_DIR}/test-artifacts/browser
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(browser.firsthour PROPERTIES
  LABELS browser
  TIMEOUT 300
  RUN_SERIAL TRUE)

# Access control (issue 21): sign-in through /?token=, a run on the session cookie, no CSP violation.
add_test(NAME browser.auth
  COMMAND ${NODE_PROGRAM} ${CMAKE_CURRENT_SOURCE_DIR}/auth.test.mjs
          --server $<TARGET_FILE:cdnc-server>
          --web-root ${PROJECT_SOURCE_DIR}/web
          --artifacts ${PROJECT_SOURCE_DIR}/test-artifacts/browser
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(browser.auth PROPERTIES
  LABELS browser
  TIMEOUT 240
  RUN_SERIAL TRUE)

# The plan overlay (issue 20, item 5): a hovered or pinned time's predicted path on figure 4a, for
# an mpc run (its plan), a reopened one, and an online cdnc run (its prediction).
add_test(NAME browser.plan
  COMMAND ${NODE_PROGRAM} ${CMAKE_CURRENT_SOURCE_DIR}/plan.test.mjs
          --server $<TARGET_FILE:cdnc-server>
          --web-root ${PROJECT_SOURCE_DIR}/web
          --artifacts ${PROJECT_SOURCE_DIR}/test-artifacts/browser
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(browser.plan PROPERTIES
  LABELS browser
  TIMEOUT 240
  RUN_SERIAL TRUE)

# The path editor (issue 19, item 5): waypoints, CSV upload, examples, preview and warnings, clicks
# and drags on 4a, a run that keeps its route and its reopening; writes docs/img/path-editor.png.
add_test(NAME browser.paths
  COMMAND ${NODE_PROGRAM} ${CMAKE_CURRENT_SOURCE_DIR}/paths.test.mjs
          --server $<TARGET_FILE:cdnc-server>
          --web-root ${PROJECT_SOURCE_DIR}/web
          --artifacts ${PROJECT_SOURCE_DIR}/test-artifacts/browser
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(browser.paths PROPERTIES
  LABELS browser
  TIMEOUT 240
  RUN_SERIAL TRUE)

# Issue 32: the dashboard tells the truth about every run (routes, MPC, study, address, phone,
# timeline, small lies), at 1400×900 and 390×844.
add_test(NAME browser.truth
  COMMAND ${NODE_PROGRAM} ${CMAKE_CURRENT_SOURCE_DIR}/truth.test.mjs
          --server $<TARGET_FILE:cdnc-server>
          --web-root ${PROJECT_SOURCE_DIR}/web
          --artifacts ${PROJECT_SOURCE_DIR}/test-artifacts/browser
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(browser.truth PROPERTIES
  LABELS browser
  TIMEOUT 600
  RUN_SERIAL TRUE)

# The form's Plant section (issue 28): its fields in the run, 4a's measured dots, Model vs MuJoCo.
add_test(NAME browser.plant
  COMMAND ${NODE_PROGRAM} ${CMAKE_CURRENT_SOURCE_DIR}/plant.test.mjs
          --server $<TARGET_FILE:cdnc-server>
          --web-root ${PROJECT_SOURCE_DIR}/web
          --artifacts ${PROJECT_SOURCE_DIR}/test-artifacts/browser
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(browser.plant PROPERTIES
  LABELS browser
  TIMEOUT 240
  RUN_SERIAL TRUE)

# The optimiser comparison page (issue 33): posted, polled, table and figures.
add_test(NAME browser.optimizers
  COMMAND ${NODE_PROGRAM} ${CMAKE_CURRENT_SOURCE_DIR}/optimizers.test.mjs
          --server $<TARGET_FILE:cdnc-server>
          --web-root ${PROJECT_SOURCE_DIR}/web
          --artifacts ${PROJECT_SOURCE_DIR}/test-artifacts/browser
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(browser.optimizers PROPERTIES
  LABELS browser
  TIMEOUT 240
  RUN_SERIAL TRUE)

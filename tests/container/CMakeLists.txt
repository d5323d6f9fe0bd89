# The container test: builds the repository's Dockerfile with podman, runs the image and checks
# /api/health, the dashboard, the HEALTHCHECK, the non-root user and a prompt stop on SIGTERM.
# Needs root and `apt-get install -y podman buildah runc debootstrap curl`; the first run also
# makes the debian:bookworm-slim base image with debootstrap (kept in podman's storage).
#   ctest -L container --output-on-failure
find_program(BASH_PROGRAM bash REQUIRED)
add_test(NAME container
  COMMAND ${BASH_PROGRAM} ${CMAKE_CURRENT_SOURCE_DIR}/test-image.sh
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(container PROPERTIES
  LABELS container
  TIMEOUT 1800
  # podman keeps one image store: never two container tests at once.
  RESOURCE_LOCK podman
  ENVIRONMENT "CDNC_CONTAINER_WORKDIR=${CMAKE_CURRENT_BINARY_DIR}/work")

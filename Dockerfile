# cdnc-server image: the tuning service and its dashboard.
#
#   docker build -t cdnc .
#   docker run --rm -p 127.0.0.1:8080:8080 cdnc          # then open http://127.0.0.1:8080/
#   docker run --rm --entrypoint cdnc cdnc --help        # the CLI is in the image too
#
# Without a Docker engine (see tests/container/test-image.sh for the podman set-up):
#   podman build --pull=never --format docker -t cdnc .
# (--format docker keeps the HEALTHCHECK, which the OCI image format cannot hold.)
#
# Runs are kept in the volume /data (SQLite, WAL): mount one to keep them across containers,
#   docker run -v cdnc-data:/data -p 127.0.0.1:8080:8080 cdnc
#
# Stages: `web` vendors the dashboard's npm dependencies (uPlot, Swagger UI), `build` compiles
# and runs `cmake --install` into a staging tree, the last stage holds that installed layout
# (/usr/local/bin/{cdnc,cdnc-server}, /usr/local/share/cdnc/web with openapi.json) and the
# runtime libraries.

# ---- web: npm ci + vendor step (only when the repository has a package.json) ----------------
FROM debian:bookworm-slim AS web
WORKDIR /src
# CMakeLists.txt is listed so that the COPY has a source while package*.json does not exist yet.
COPY CMakeLists.txt package*.json ./
RUN if [ -f package.json ]; then \
      apt-get update \
      && apt-get install -y --no-install-recommends nodejs npm ca-certificates \
      && apt-get clean && rm -rf /var/lib/apt/lists/*; \
    fi
COPY . .
# Behind a TLS-intercepting proxy, hand npm the proxy's CA without baking it into a layer:
#   --secret id=npm_ca,src=/etc/ssl/certs/ca-certificates.crt   (optional; podman and BuildKit)
# Swagger UI's dependency @scarf/scarf reports installs unless told not to.
ENV SCARF_ANALYTICS=false
RUN --mount=type=secret,id=npm_ca \
    set -e; \
    if [ -s /run/secrets/npm_ca ]; then export NODE_EXTRA_CA_CERTS=/run/secrets/npm_ca; fi; \
    if [ -f package-lock.json ]; then \
      npm ci --omit=dev --no-audit --no-fund; \
    elif [ -f package.json ]; then \
      echo "warning: package.json without package-lock.json, using npm install" >&2; \
      npm install --omit=dev --no-audit --no-fund; \
    fi; \
    # package.json's postinstall runs the vendor step; run it here if it did not.
    if [ -f package.json ] && [ ! -d web/vendor ]; then npm run --if-present vendor; fi; \
    mkdir -p web

# ---- build: compile cdnc-server and cdnc -----------------------------------------------------
FROM debian:bookworm-slim AS build
# libgl-dev and libopengl-dev only because libmujoco-dev's CMake config calls
# find_dependency(OpenGL) without depending on them; nothing here links OpenGL.
RUN apt-get update \
    && apt-get install -y --no-install-recommends \
         cmake g++ make pkg-config \
         libcpp-httplib-dev nlohmann-json3-dev libspdlog-dev libsqlite3-dev libeigen3-dev libmujoco-dev \
         libpagmo-dev libgl-dev libopengl-dev \
    && apt-get clean && rm -rf /var/lib/apt/lists/*
WORKDIR /src
COPY . .
# web/ with its vendored files, so that `cmake --install` installs the complete web root.
COPY --from=web /src/web/ /src/web/
RUN cmake -S /src -B /build -DCMAKE_BUILD_TYPE=Release -DCMAKE_INSTALL_PREFIX=/usr/local \
      -DCDNC_BUILD_TESTS=OFF -DCDNC_BUILD_BENCH=OFF \
    && cmake --build /build --parallel "$(nproc)" \
    && DESTDIR=/stage cmake --install /build --strip

# ---- runtime ---------------------------------------------------------------------------------
FROM debian:bookworm-slim
# Runtime libraries only (ldd on the binaries: httplib pulls libssl3, libbrotli1 and zlib1g,
# spdlog libfmt9, MuJoCo (engine mujoco) libccd2, liblodepng0, libqhull-r8.0 and libtinyxml2-9,
# pagmo libtbb12 and libboost-serialization1.74.0; libstdc++6 and libgcc-s1 are in the base image).
RUN apt-get update \
    && apt-get install -y --no-install-recommends libcpp-httplib0.11 libspdlog1.10 libsqlite3-0 libmujoco2.2.2 libpagmo8 \
    && apt-get clean && rm -rf /var/lib/apt/lists/* \
    && useradd --uid 10001 --user-group --home-dir /nonexistent --no-create-home \
         --shell /usr/sbin/nologin cdnc \
    && mkdir /data && chown 10001:10001 /data
# The installed layout as `cmake --install` made it: cdnc-server finds its web root at
# ../share/cdnc/web from its own path, so no --web-root is needed.
COPY --from=build /stage/usr/local/ /usr/local/
# Fail the build, not the first start, if a shared library is missing.
RUN ! ldd /usr/local/bin/cdnc-server /usr/local/bin/cdnc | grep 'not found' \
    && /usr/local/bin/cdnc-server --help >/dev/null

# Numeric, so that Kubernetes' runAsNonRoot can verify it.
USER 10001:10001
VOLUME /data
EXPOSE 8080
# The server is PID 1 (exec form, no shell) and stops on SIGTERM, open event streams included.
STOPSIGNAL SIGTERM
# No curl in the slim image: bash's /dev/tcp sends GET /api/health and requires a 200 status line.
HEALTHCHECK --interval=15s --timeout=3s --start-period=5s --retries=3 \
  CMD ["/bin/bash", "-c", "exec 3<>/dev/tcp/127.0.0.1/8080 || exit 1; printf 'GET /api/health HTTP/1.0\\r\\nHost: localhost\\r\\nConnection: close\\r\\n\\r\\n' >&3; IFS= read -r -t 2 status <&3 || exit 1; case $status in 'HTTP/1.'?' 200 '*) exit 0 ;; *) echo \"unhealthy: $status\"; exit 1 ;; esac"]
# Extra arguments to `docker run cdnc ...` are appended to these.
ENTRYPOINT ["/usr/local/bin/cdnc-server", "--host", "0.0.0.0", "--port", "8080", "--data-dir", "/data"]

# The image the manifests run: Debian 12 with updraft built by its own scripts.
#   docker build -f deploy/k8s/Dockerfile -t updraft:0.2 .
# (Not built in this project's CI: its machines run no container engine.)
FROM debian:bookworm-slim
WORKDIR /opt/updraft
COPY . .
RUN apt-get update -qq && ./scripts/setup && UPDRAFT_BUILD_TYPE=Release ./scripts/build -DUPDRAFT_BUILD_TESTS=OFF \
      -DUPDRAFT_BUILD_BENCHMARKS=OFF && rm -rf /var/lib/apt/lists/*
ENV PATH=/opt/updraft/build/bin:$PATH

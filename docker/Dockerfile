# One image for every mi20 module, built from the repository root:
#   docker build -f docker/Dockerfile -t mi20 .
# The first stage builds the one wheel from the sources (.dockerignore sends only those and
# configs/ as the build context), so a dist/ folder of old wheels plays no part; the second
# installs it and compiles the kernels into the image, so that no container waits on numba.
FROM python:3.11-slim AS wheel
COPY pyproject.toml README.md /src/
COPY mi20/ /src/mi20/
COPY protocol/ /src/protocol/
COPY services/ /src/services/
RUN pip wheel --no-cache-dir --no-deps -w /wheel /src

FROM python:3.11-slim
RUN useradd --create-home --uid 1000 mi20 && usermod -aG dialout mi20
COPY --from=wheel /wheel/ /tmp/wheels/
RUN pip install --no-cache-dir /tmp/wheels/mi20-*.whl && rm -rf /tmp/wheels
# the working folder holds configs/ as a clone does, so every command's default
# --config configs/system.toml works here as it does there
RUN mkdir -p /opt/mi20/cache && chown -R mi20:mi20 /opt/mi20
WORKDIR /opt/mi20
COPY --chown=mi20:mi20 configs/ /opt/mi20/configs/
USER mi20
# the compiled kernels' cache (docs/notes/runtime.md), filled here once and for all
ENV MI20_CACHE_DIR=/opt/mi20/cache
# numba keys its cached code by the CPU it was compiled for: for the build machine's, a field
# PC with another CPU would compile again, for a minute, in its first container. Compiled
# for a generic x86-64 (here and in every container), the image's kernels serve any PC.
ENV NUMBA_CPU_NAME=generic
RUN MI20_JIT=compile python -m mi20.services.kernels
ENTRYPOINT ["mi20"]
CMD ["--help"]

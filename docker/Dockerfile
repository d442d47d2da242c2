# One image for every mi20 module. Build the wheel first, from the repository root:
#   python3 -m pip wheel --no-deps -w dist . && docker build -f docker/Dockerfile -t mi20 .
# (.dockerignore sends only the wheel and configs/ as the build context.)
FROM python:3.11-slim
RUN useradd --create-home mi20 && usermod -aG dialout mi20
COPY dist/*.whl /tmp/wheels/
RUN pip install --no-cache-dir /tmp/wheels/*.whl && rm -rf /tmp/wheels
# the working folder holds configs/ as a clone does, so every command's default
# --config configs/system.toml works here as it does there
RUN mkdir -p /opt/mi20 && chown mi20:mi20 /opt/mi20
WORKDIR /opt/mi20
COPY --chown=mi20:mi20 configs/ /opt/mi20/configs/
USER mi20
ENTRYPOINT ["mi20"]
CMD ["--help"]

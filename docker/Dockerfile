# One image for every mi20 module. Build the wheel first, from the repository root:
#   python3 -m pip wheel --no-deps -w dist . && docker build -f docker/Dockerfile -t mi20 .
FROM python:3.11-slim
RUN useradd --create-home mi20 && usermod -aG dialout mi20
COPY dist/*.whl /tmp/wheels/
RUN pip install --no-cache-dir /tmp/wheels/*.whl && rm -rf /tmp/wheels
COPY configs/ /etc/mi20/
USER mi20
WORKDIR /home/mi20
ENTRYPOINT ["mi20"]
CMD ["--help"]

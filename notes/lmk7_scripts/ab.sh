#!/bin/bash
. /work/venv/bin/activate
export OPENBLAS_NUM_THREADS=1
cd /tmp/lmk7
for rep in 1 2 3; do
  nice -n 10 python /tmp/lmk7/ab.py /tmp/base7 >> /tmp/lmk7/ab.jsonl
  nice -n 10 python /tmp/lmk7/ab.py /work/wt/lmk7 >> /tmp/lmk7/ab.jsonl
done
echo done >> /tmp/lmk7/ab.jsonl

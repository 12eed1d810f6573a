# The example TCU in C: `make -C examples/c_tcu` builds examples/c_tcu/tcu.
# dbc_gen.h is generated from the DBCs by gen_dbc_header.py (committed; `make header` rewrites it).
CC ?= cc
CFLAGS ?= -std=c99 -O2 -Wall -Wextra -pedantic
PYTHON ?= python3

tcu: tcu.c tcu_ctrl.c tcu_ctrl.h uds.c uds.h sil_client.c sil_client.h dbc_gen.h
	$(CC) $(CFLAGS) -o $@ tcu.c tcu_ctrl.c uds.c sil_client.c -lm

header:
	$(PYTHON) gen_dbc_header.py

clean:
	rm -f tcu

.PHONY: header clean

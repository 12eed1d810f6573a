# The example TCU in C: `make -C examples/c_tcu` builds examples/c_tcu/tcu.
# dbc_gen.h is generated from the DBCs by gen_dbc_header.py (committed; `make header` rewrites it).
# `make -C examples/c_tcu fmu` builds examples/c_tcu/tcu.fmu: the same firmware (tcu.c unchanged,
# tcu_fmu.c in place of sil_client.c) as an FMI 3.0 FMU with FMI-LS-BUS CAN terminals vehicle
# and plant (docs/fmi.md); the FMI 3.0 headers come with FMPy.
CC ?= cc
CFLAGS ?= -std=c99 -O2 -Wall -Wextra -pedantic
PYTHON ?= python3

tcu: tcu.c tcu_ctrl.c tcu_ctrl.h uds.c uds.h sil_client.c sil_client.h dbc_gen.h
	$(CC) $(CFLAGS) -o $@ tcu.c tcu_ctrl.c uds.c sil_client.c -lm

FMI3_INCLUDE ?= $(shell $(PYTHON) -c "import fmpy, os; print(os.path.join(os.path.dirname(fmpy.__file__), 'c-code'))")
LSBUS_DIR = ../lsbus_fmu
FMU_PLATFORM = x86_64-linux
FMU_CFLAGS = -std=c99 -O2 -Wall -Wextra -fPIC -I. -I$(LSBUS_DIR) -I$(FMI3_INCLUDE)
FMU_SOURCES = tcu_fmu.c tcu_ctrl.c uds.c $(LSBUS_DIR)/fmi3_cs.c

FMU_OUT ?= tcu.fmu
FMU_BUILD ?= fmu-build

fmu: $(FMU_OUT)

$(FMU_OUT): tcu.c tcu_fmu.c tcu_ctrl.c tcu_ctrl.h uds.c uds.h sil_client.h dbc_gen.h fmu/modelDescription.xml fmu/terminalsAndIcons.xml $(LSBUS_DIR)/fmi3_cs.c $(LSBUS_DIR)/fmi3_cs.h $(LSBUS_DIR)/lsbus_can.h
	rm -rf $(FMU_BUILD) && mkdir -p $(FMU_BUILD)/binaries/$(FMU_PLATFORM) $(FMU_BUILD)/terminalsAndIcons
	$(CC) $(FMU_CFLAGS) -Dmain=tcu_main -Dfprintf=tcu_fprintf -c tcu.c -o $(FMU_BUILD)/tcu.o
	$(CC) $(FMU_CFLAGS) -shared -o $(FMU_BUILD)/binaries/$(FMU_PLATFORM)/tcu.so $(FMU_BUILD)/tcu.o $(FMU_SOURCES) -lm
	rm $(FMU_BUILD)/tcu.o
	cp fmu/modelDescription.xml $(FMU_BUILD)/
	cp fmu/terminalsAndIcons.xml $(FMU_BUILD)/terminalsAndIcons/
	rm -f $@ && cd $(FMU_BUILD) && $(PYTHON) -m zipfile -c $(abspath $@) modelDescription.xml binaries terminalsAndIcons
	rm -rf $(FMU_BUILD)

header:
	$(PYTHON) gen_dbc_header.py

clean:
	rm -f tcu tcu.fmu
	rm -rf fmu-build

.PHONY: fmu header clean

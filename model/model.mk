# model/: the double-precision physics (host only) and feeder-model.

MODEL_SRC := model/ini.c model/params.c model/modeshape.c model/beam.c model/modal.c \
             model/transport.c model/follow.c model/bands.c model/feeder.c model/codegen.c model/fit.c model/fit_plot.c model/plot.c model/cli/args.c model/cli/json.c
MODEL_OBJ := $(MODEL_SRC:%.c=$(HOST)/obj/%.o)
MODEL_LIB := $(HOST)/libfeedermodel.a
MODEL_LDLIBS := -lgsl -lgslcblas -lm
FEEDER_MODEL := $(HOST)/feeder-model

$(MODEL_LIB): $(MODEL_OBJ)
	@mkdir -p $(@D)
	rm -f $@ && ar rcs $@ $^

# the command table, then one file per command group (model/cli/cli.h)
FEEDER_MODEL_SRC := model/cli/feeder_model.c model/cli/cli.c model/cli/cmd_beam.c model/cli/cmd_part.c \
                    model/cli/cmd_hysteresis.c model/cli/cmd_fit.c model/cli/cmd_codegen.c
FEEDER_MODEL_OBJ := $(FEEDER_MODEL_SRC:%.c=$(HOST)/obj/%.o)
$(FEEDER_MODEL): $(FEEDER_MODEL_OBJ) $(MODEL_LIB)
	$(HOST_CC) $^ $(MODEL_LDLIBS) -o $@

HOST_TOOLS += $(FEEDER_MODEL)


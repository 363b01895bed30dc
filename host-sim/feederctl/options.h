/* options.h - feederctl's command line: every option by name, the words
 * parsed into options and positional arguments, strict numbers.
 *
 * An option ("--name", with a value in the next word or a flag) may stand
 * anywhere, before or after the command; each at most once. Every other
 * word is positional: the command, then its arguments (a word starting
 * with one '-' is positional too: set-param's VALUE may be negative).
 * Which options a command takes is the command table's (commands.h);
 * here is only what every option is.
 *
 * Host only; pure but for the messages (exit_status.h). */
#ifndef FEEDERCTL_OPTIONS_H
#define FEEDERCTL_OPTIONS_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

typedef enum {
    /* the session's, for every command (session.h) */
    OPT_CAN,
    OPT_NODE,
    OPT_TIMEOUT_MS,
    OPT_BITRATE,
    /* the commands', in the order the help lists them */
    OPT_PARAMS,
    OPT_FROM,
    OPT_TO,
    OPT_STEP,
    OPT_DWELL_MS,
    OPT_VOLTAGE,
    OPT_MM_S,
    OPT_UM,
    OPT_PER_MIN,
    OPT_FREQ,
    OPT_RAMP_MS,
    OPT_TARGET,
    OPT_OUT,
    OPT_PLOT,
    OPT_BLOB,
    OPT_CSV,
    OPT_JSON,
    OPT_KEEP_ALIVE,
    OPT_RESTART,
    OPT_NO_RESET,
    OPT_SERIAL,
    OPT_COUNT
} opt_id;

/* A set of options, one bit per opt_id. */
typedef uint32_t opt_set;
#define OPT_BIT(id) ((opt_set)1u << (id))
#define OPT_SESSION (OPT_BIT(OPT_CAN) | OPT_BIT(OPT_NODE) | OPT_BIT(OPT_TIMEOUT_MS) | OPT_BIT(OPT_BITRATE))
_Static_assert(OPT_COUNT <= 32, "opt_set holds one bit per option");

typedef struct {
    const char *name;  /* "--voltage" */
    const char *value; /* its value's placeholder ("V"); NULL: a flag */
    const char *help;  /* what it is, one short line (the command's help says what it does there) */
} opt_info;

/* The option id's description (id < OPT_COUNT). */
const opt_info *opt_info_of(opt_id id);

/* The option and its value's placeholder as the help writes them
 * ("--voltage V", "--json") into buf. */
void opt_words(opt_id id, char *buf, size_t n);

/* An option by its name ("--voltage"): its id, or -1. */
int opt_lookup(const char *name);

enum { OPT_MAX_WORDS = 4 }; /* positional words: the command and up to three arguments */

typedef struct {
    const char *val[OPT_COUNT];     /* each option as given: its value, "" for a flag; NULL absent */
    const char *pos[OPT_MAX_WORDS]; /* the positional words in order; pos[0] the command */
    int npos;
} opt_values;

/* argv[1..argc) into *v. 0, or EXIT_USAGE with one line printed: an
 * unknown option, an option without its value, one given twice, more
 * than OPT_MAX_WORDS positional words. */
int opt_parse(int argc, char *const argv[], opt_values *v);

/* --help or -h anywhere in argv[1..argc): true, with *command the command
 * word if there is one (else NULL). Never fails: asking for help works
 * whatever else the line holds. */
bool opt_help_asked(int argc, char *const argv[], const char **command);

static inline bool opt_given(const opt_values *v, opt_id id)
{
    return v->val[id] != NULL;
}

/* Strict numbers: the whole string, finite (double), in [min, max]
 * (long, decimal). 0, or -1 with *out untouched. */
int opt_double(const char *s, double *out);
int opt_long(const char *s, long min, long max, long *out);

#endif

/* feederctl: the feeder's host tool, over CAN (docs/protocol.md).
 *
 *   feederctl --can TRANSPORT [--node N] [--timeout-ms T] [--bitrate B] COMMAND [ARGUMENTS] [OPTIONS]
 *   feederctl [COMMAND] --help
 *
 * The commands are the table's (commands.h; `feederctl --help` lists
 * them). A run: the words parsed (options.h), the command's words and
 * files checked, so that bad input is one line on stderr, exit 2 and
 * nothing sent; then the session (session.h) and the command. Every frame
 * is encoded and decoded with the firmware's own codec (protocol.h); each
 * command waits for its answers up to the timeout; --node 0 broadcasts
 * (the commands that allow it) and collects every node's answer.
 *
 * Exit status (exit_status.h): 0 done; 1 rejected (the reason printed);
 * 2 bad arguments; 3 no answer; 4 the transport failed. */
#include <stdio.h>
#include <string.h>

#include "host-sim/feederctl/commands.h"
#include "host-sim/feederctl/exit_status.h"
#include "host-sim/feederctl/options.h"
#include "host-sim/feederctl/session.h"

/* --help anywhere: the whole help, or the command's. */
static int help(const char *word)
{
    if (!word) {
        fc_help(stdout);
        return 0;
    }
    const fc_cmd *cmd = fc_command_find(word);
    if (!cmd) {
        return usage_error("unknown command '%s'", word);
    }
    fc_command_help(stdout, cmd);
    return 0;
}

/* "recipe save 3 NAME" is the command recipe-save: the group's word and the
 * next positional word joined (an option's value is not a word). argv is
 * rewritten in place (the joined word in buf, the rest moved up). */
static int join_group(int argc, char **argv, char *buf, size_t n)
{
    for (int i = 1; i < argc; i++) {
        const char *w = argv[i];
        if (w[0] == '-' && w[1] == '-') {
            int id = opt_lookup(w);
            if (id >= 0 && opt_info_of((opt_id)id)->value) {
                i++;
            }
            continue;
        }
        if (strcmp(w, "recipe") != 0 || i + 1 >= argc || argv[i + 1][0] == '-') {
            return argc; /* the first positional word is the command */
        }
        snprintf(buf, n, "recipe-%s", argv[i + 1]);
        argv[i] = buf;
        for (int k = i + 1; k + 1 < argc; k++) {
            argv[k] = argv[k + 1];
        }
        return argc - 1;
    }
    return argc;
}

int main(int argc, char **argv)
{
    static char joined[64];
    argc = join_group(argc, argv, joined, sizeof joined);
    const char *word;
    if (opt_help_asked(argc, argv, &word)) {
        return help(word);
    }
    opt_values v;
    session_config sc;
    int rc = opt_parse(argc, argv, &v);
    if (rc || (rc = session_config_parse(&v, &sc))) {
        return rc;
    }
    if (!v.npos) {
        return usage_error("no command");
    }
    if ((rc = session_config_transport(&sc))) {
        return rc;
    }
    const fc_cmd *cmd = fc_command_find(v.pos[0]);
    if (!cmd) {
        return usage_error("unknown command '%s'", v.pos[0]);
    }
    usage_hint(cmd->name);
    fc_call call = {.cmd = cmd, .opt = &v, .node = sc.node};
    call.req.node = (uint8_t)sc.node;
    snprintf(call.what, sizeof call.what, "%s", cmd->name);
    if ((rc = fc_check_words(cmd, &v, sc.node)) || (cmd->check && (rc = cmd->check(&call)))) {
        return rc;
    }
    session_catch_signals();
    session s;
    if ((rc = session_open(&s, &sc, (cmd->flags & FC_ALL_NODES) != 0))) {
        return rc;
    }
    rc = cmd->run(&s, &call);
    session_close(&s);
    return rc;
}

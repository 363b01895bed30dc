/* test_assert.c - a broken precondition stops the firmware at its site
 * (firmware/base/assert.h). On the host fw_assert_failed prints the file
 * and line and aborts: each case calls one module against its contract in
 * a child process and expects SIGABRT with that module's file named on
 * stderr; the same call kept within the contract returns. FW_PROVEN is
 * compiled to nothing: its condition is never evaluated. */
#include <setjmp.h>
#include <signal.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmocka.h>

#include "firmware/base/assert.h"
#include "firmware/boot/common/image.h"
#include "firmware/proto/transfer.h"
#include "firmware/store/config.h"
#include "firmware/tick/tick.h"

typedef void (*call_fn)(void);

/* Runs fn in a child with stderr on a pipe. Returns the child's wait
 * status; what it wrote on stderr into err. */
static int run_child(call_fn fn, char *err, size_t cap)
{
    int fd[2];
    assert_int_equal(pipe(fd), 0);
    fflush(NULL);
    pid_t pid = fork();
    assert_true(pid >= 0);
    if (pid == 0) {
        signal(SIGABRT, SIG_DFL);
        close(fd[0]);
        dup2(fd[1], 2);
        fn();
        _exit(0);
    }
    close(fd[1]);
    size_t n = 0;
    ssize_t r;
    while (n + 1 < cap && (r = read(fd[0], err + n, cap - 1 - n)) > 0) {
        n += (size_t)r;
    }
    err[n] = 0;
    close(fd[0]);
    int status = 0;
    assert_int_equal(waitpid(pid, &status, 0), pid);
    return status;
}

static void expect_abort_at(call_fn fn, const char *file)
{
    char err[512];
    int st = run_child(fn, err, sizeof err);
    assert_true(WIFSIGNALED(st));
    assert_int_equal(WTERMSIG(st), SIGABRT);
    assert_non_null(strstr(err, file));
    assert_non_null(strstr(err, "firmware assertion failed"));
}

static void expect_return(call_fn fn)
{
    char err[512];
    int st = run_child(fn, err, sizeof err);
    assert_true(WIFEXITED(st));
    assert_int_equal(WEXITSTATUS(st), 0);
    assert_string_equal(err, "");
}

static void cfg_index_past_end(void)
{
    (void)cfg_get((cfg_index)CFG_COUNT);
}

static void cfg_index_last(void)
{
    (void)cfg_get((cfg_index)(CFG_COUNT - 1));
}

static void snapshot_null(void)
{
    tick_snapshot(NULL);
}

static void image_inspect_null_out(void)
{
    static const uint8_t slot[64];
    boot_image_inspect(slot, sizeof slot, 0, 1, 0, 0, NULL);
}

static void image_inspect_ok(void)
{
    static uint8_t slot[64];
    memset(slot, 0xFF, sizeof slot);
    hal_image_slot_info info;
    boot_image_inspect(slot, sizeof slot, 0, 1, 0, 0, &info);
}

static fw_status begin_ok(uint32_t len, uint32_t crc)
{
    (void)len;
    (void)crc;
    return FW_OK;
}

static void sink_without_commit(void)
{
    static const transfer_sink half = {.begin = begin_ok};
    transfer_register(TRANSFER_TARGET_COEFFS, &half);
}

static void sink_none(void)
{
    transfer_register(TRANSFER_TARGET_COEFFS, NULL); /* unregisters: allowed */
}

static void test_config_index(void **unused)
{
    (void)unused;
    expect_abort_at(cfg_index_past_end, "firmware/store/config.c:");
    expect_return(cfg_index_last);
}

static void test_tick_snapshot(void **unused)
{
    (void)unused;
    expect_abort_at(snapshot_null, "firmware/tick/tick.c:");
}

static void test_image_inspect(void **unused)
{
    (void)unused;
    expect_abort_at(image_inspect_null_out, "firmware/boot/common/image.c:");
    expect_return(image_inspect_ok);
}

static void test_transfer_sink(void **unused)
{
    (void)unused;
    expect_abort_at(sink_without_commit, "firmware/proto/transfer.c:");
    expect_return(sink_none);
}

static void test_proven_not_evaluated(void **unused)
{
    (void)unused;
    int n = 0;
    FW_PROVEN(n++ == 0, "test: the condition is only type-checked");
    assert_int_equal(n, 0);
    FW_ASSERT(n++ == 0); /* evaluated once, holds */
    assert_int_equal(n, 1);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_config_index),         cmocka_unit_test(test_tick_snapshot),
        cmocka_unit_test(test_image_inspect),        cmocka_unit_test(test_transfer_sink),
        cmocka_unit_test(test_proven_not_evaluated),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}

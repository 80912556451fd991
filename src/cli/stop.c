/* SIGINT and SIGTERM while `sweep` or `paper` runs studies: caught into one flag. */
#include <signal.h>
#include <string.h>

#include "cli.h"

volatile sig_atomic_t sf_cli_stop_signal = 0;

/* The flag holds the signal, for the exit status. */
static void on_stop_signal(int sig)
{
    sf_cli_stop_signal = sig;
}

void sf_cli_catch_stop(sf_cli_saved_signals *old)
{
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_stop_signal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, old ? &old->sigint : NULL);
    sigaction(SIGTERM, &sa, old ? &old->sigterm : NULL);
}

void sf_cli_release_stop(const sf_cli_saved_signals *old)
{
    sigaction(SIGINT, &old->sigint, NULL);
    sigaction(SIGTERM, &old->sigterm, NULL);
}

int sf_cli_stopped_by(void)
{
    return sf_cli_stop_signal ? (int)sf_cli_stop_signal : SIGINT;
}

const char *sf_cli_signal_name(int sig)
{
    return sig == SIGTERM ? "SIGTERM" : "SIGINT";
}

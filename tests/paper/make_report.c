/* Writes a synthetic study and everything the paper layer draws from it, report included, into
 * DIR: the input of the browser check of report.html. */
#include <math.h>
#include <stdio.h>
#include <sys/stat.h>

#include "siloflow/status.h"
#include "siloflow/paper.h"
#include "synth.h"

int main(int argc, char **argv)
{
    if (argc != 2) {
        fprintf(stderr, "usage: %s DIR\n", argv[0]);
        return 2;
    }
    char msg[1024], study[1024];
    snprintf(study, sizeof study, "%s/study", argv[1]);
    mkdir(argv[1], 0777);
    if (synth_study(study, 0.01, msg, sizeof msg) != 0) {
        fprintf(stderr, "%s\n", msg);
        return 1;
    }
    const char *dirs[1] = {study};
    sf_paper_item_info infos[SF_PAPER_ITEM_COUNT];
    for (int i = 0; i < SF_PAPER_ITEM_COUNT; i++)
        if (sf_paper_draw(sf_paper_item_at(i), dirs, 1, argv[1], NULL, &infos[i], msg, sizeof msg) != SF_OK) {
            fprintf(stderr, "%s: %s\n", sf_paper_item_name(sf_paper_item_at(i)), msg);
            return 1;
        }
    sf_paper_report_meta meta = {"test", false, 1, NAN, NULL};
    if (sf_paper_report(argv[1], infos, SF_PAPER_ITEM_COUNT, &meta, msg, sizeof msg) != SF_OK) {
        fprintf(stderr, "%s\n", msg);
        return 1;
    }
    return 0;
}

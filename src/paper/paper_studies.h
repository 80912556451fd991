/* Private: the study files of the paper, embedded at build time from studies/paper. */
#ifndef SILOFLOW_PAPER_STUDIES_H
#define SILOFLOW_PAPER_STUDIES_H

typedef struct sf_paper_study_text {
    const char *name; /* "fig2" */
    int quick;        /* 1 for the CI-sized variant */
    const char *text; /* the INI text */
} sf_paper_study_text;

extern const sf_paper_study_text sf_paper_study_texts[];
extern const int sf_paper_study_text_count;

#endif

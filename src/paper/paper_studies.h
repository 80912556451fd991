/* Private: the study files of the papers, embedded at build time from studies/paper and
 * studies/paper-clogging. */
#ifndef SILOFLOW_PAPER_STUDIES_H
#define SILOFLOW_PAPER_STUDIES_H

typedef struct sf_paper_study_text {
    const char *name; /* "fig2" */
    int quick;        /* 1 for the CI-sized variant */
    const char *text; /* the INI text */
} sf_paper_study_text;

extern const sf_paper_study_text sf_paper_study_texts[];
extern const int sf_paper_study_text_count;
/* The clogging paper's, from studies/paper-clogging. */
extern const sf_paper_study_text sf_clog_study_texts[];
extern const int sf_clog_study_text_count;

#endif

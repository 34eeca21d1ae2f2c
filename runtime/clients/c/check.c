/* Compiled by scripts/check-c-header.sh with -std=c11 -Wall -Wextra -Werror -pedantic: the
 * header's _Static_asserts hold on this compiler, and a C client can fill a text-mode request. */
#include <string.h>

#include "lingo_ipc.h"

static void set_str64(lingo_FixedStr64 *f, const char *s) {
    size_t n = strlen(s);
    if (n > LINGO_LABEL_LEN) {
        n = LINGO_LABEL_LEN;
    }
    memset(f, 0, sizeof *f);
    memcpy(f->bytes, s, n);
    f->len = (uint32_t)n;
}

/* The README instruction as a text-mode request: the daemon embeds the phrases. */
void lingo_example_request(lingo_GroundRequest *r, uint64_t sequence) {
    memset(r, 0, sizeof *r);
    r->sequence = sequence;
    r->top_k = 3;
    r->source_flags = LINGO_SOURCE_LABEL_KNOWN;
    set_str64(&r->source_label, "cyan bowl");
    r->relations[0].predicate = LINGO_PREDICATE_ABOVE;
    set_str64(&r->relations[0].reference, "chocolate");
    r->relations[1].predicate = LINGO_PREDICATE_LEFT;
    set_str64(&r->relations[1].reference, "silver spoon");
    r->relation_count = 2;
}

int lingo_reply_ok(const lingo_GroundReply *g) { return g->error == LINGO_ERROR_OK; }

const char *lingo_request_type_name(void) { return LINGO_GROUND_REQUEST_TYPE_NAME; }

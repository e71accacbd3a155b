static int sf_is_blank(char c)
{
    return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == ',';
}

/* One row of numbers: text after '#' is dropped; up to n values separated by blanks or commas go to v.
 * Returns how many values the row holds (0: a blank line), or -1 after printing what is not a number. */
static int sf_read_row(char *line, long no, double *v, int n)
{
    char *p = line, *end;
    int k;
    for (end = line; *end != '\0'; ++end)
        if (*end == '#') {
            *end = '\0';
            break;
        }
    for (k = 0;; ++k) {
        double x;
        while (sf_is_blank(*p)) ++p;
        if (*p == '\0') return k;
        x = strtod(p, &end);
        if (end == p) {
            fprintf(stderr, "${name}: line %ld: not a number: %.40s\n", no, p);
            return -1;
        }
        if (k < n) v[k] = x;
        p = end;
    }
}

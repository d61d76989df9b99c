/* fdjac.c: placeholder until written */
typedef int sbai_placeholder_fdjac;

# The Euclidean demo: camera models, file readers and writers, eucsbademo.
